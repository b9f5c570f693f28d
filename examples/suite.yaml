# The example plug-ins (pillars world, frontier policy, k-NN learner, proximity-count metric,
# a gym agent) in one suite;
# the plug-in modules sit next to this file, which is where `plugins:` are looked for
# first. Run: .venv/bin/python -m harness run examples/suite.yaml
# Settings are the examples' defaults; nothing was chosen from test results.
name: examples
seed: 5
problem: {kind: hidden_unc, T: 6}
datasets:
  - name: pillars_2d
    world: pillars
    dimension: 2
    train: 3
    test: 4
  - name: pillars_3d
    world: pillars
    pose_graph: {kind: dome, n: 20, radius: 4.0}
    sensor: {kind: depth_camera, width: 80, height: 60}
    train: 3
    test: 3
policies:
  - id: random
  - id: frontier
  - id: rear_side_voxel
  - id: unobserved_voxel
  - id: gym_policy            # an agent of the Gymnasium environment (examples/gym_agents.py)
    name: gym_most_unobserved
    params: {agent: "gym_agents:most_unobserved"}
  - id: knn_agg
    params: {iterations: 2, rollins: 8}
  - id: proximity_count         # the metric plug-in as a heuristic ...
  - id: reward_agg              # ... and as a learner's feature column
    name: reward_agg_proximity
    params: {iterations: 2, rollins: 8, metrics: [proximity_count], label: absolute, actions: uniform, rollin_step: drawn, features: paper}
  - id: oracle_greedy
plugins: [pillars, frontier, knn, proximity, gym_agents]
report: {snapshots: []}
