# expect: datasets[0]: one world would need about
name: bad
seed: 1
problem: {kind: hidden_unc, T: 3}
datasets:
  - name: desk
    world: office_desk
    pose_graph: {kind: dome, n: 5000, radius: 1.3}
    sensor: {kind: depth_camera, width: 1280, height: 960}
    test: 1
policies:
  - id: random
