# Train on synthetic desks, test on a recorded desk (the paper's experiment design: its
# learner trained on procedural desks is evaluated on a TUM RGB-D recording of a desk).
#
# The recorded desk here is NOT a real recording: this machine cannot download TUM RGB-D.
# It is a desk with real meshes (desk_objects, seed 2017: pybullet_data's mug, duck,
# teddy, bunny, toys) rendered along a 300-frame path over a dome at 640x480 with the
# fr1 camera's intrinsics and Kinect-like depth noise, written in the TUM format and read
# back by the TUM loader like any recording (depth PNGs, timestamps, ground truth):
#
#     .venv/bin/python -m harness export-tum desk_objects --seed 2017 --poses 300 \
#         --noise kinect -o data/recorded_desk
#
# For the real one, download rgbd_dataset_freiburg1_desk from the TUM RGB-D page, unpack
# it and set the recorded dataset's path to its folder (the intrinsics are then fr1, from
# the folder's name); crop workspace_lo/hi to the desk (the room around it would be a
# target too).
#
# Three test datasets, one model: office_desk (primitives, the training distribution),
# desk_objects (real meshes, rendered: the shift in shapes alone) and recorded (meshes +
# depth noise + a recorded trajectory, |A| = 50 frames drawn per test world by
# farthest-point sampling). The 20 recorded test worlds are 20 pose graphs drawn from ONE
# recording: their confidence intervals are over pose graphs, not over desks.
# Targets on the recorded desk: every fused surface above the desk top (the workspace is
# cropped to the desk's volume), i.e. the objects, as on the synthetic desks.
# How the settings were chosen, on the train split only (office_desk's last quarter, the
# validation worlds): each heuristic's lambda from {0.25, 0.5, 1.0}; qval_agg at its
# defaults (m = 60, k = 16, chosen on validation worlds, README "Learner defaults").
# The budget: a first run at the paper's B = 12 m was saturated on all three datasets
# (oracle minus random below 0.03 on the test worlds, as in suites/paper/desk_3d.yaml), so
# B was chosen again by the train-worlds-only rule of desk_3d_b4.yaml, "the budget with
# the largest headroom" (scripts/headroom.py suites/desk_recorded.yaml office_desk
# budget=3,4,5,8,12 --worlds 20: 0.187, 0.181, 0.145, 0.063, 0.025): B = 3 m.
name: desk_recorded
seed: 2017
problem: {kind: hidden_con, T: 10, budget: 3.0}
datasets:
  - name: office_desk
    world: office_desk
    pose_graph: {kind: dome, n: 50, radius: 1.3, elevation: [20, 65]}
    train: 60
    test: 30
  - name: desk_objects
    world: desk_objects
    pose_graph: {kind: dome, n: 50, radius: 1.3, elevation: [20, 65]}
    train_from: office_desk
    test: 30
  - name: recorded
    world: tum_rgbd
    params:
      path: ../data/recorded_desk
      poses: 50
      workspace_lo: [-0.62, -0.37, 0.76]
      workspace_hi: [0.62, 0.37, 1.30]
    voxel_size: 0.025
    train_from: office_desk
    test: 20
policies:
  - id: random
  - id: average_entropy
    params: {lambda: [0.25, 0.5, 1.0]}
  - id: occlusion_aware
    params: {lambda: [0.25, 0.5, 1.0]}
  - id: unobserved_voxel
    params: {lambda: [0.25, 0.5, 1.0]}
  - id: rear_side_voxel
    params: {lambda: [0.25, 0.5, 1.0]}
  - id: qval_agg
    params: {label: absolute, actions: uniform, rollin_step: drawn, features: paper}
  - id: oracle_gcb
report:
  compare:
    - [qval_agg, occlusion_aware]
    - [qval_agg, random]
