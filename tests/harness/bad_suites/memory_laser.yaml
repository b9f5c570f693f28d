# expect: belief.ig_rays (100,000) x pose_graph.n (5000)
name: bad
seed: 1
problem: {kind: hidden_unc, T: 3}
datasets:
  - name: lines
    world: parallel_lines
    dimension: 2
    pose_graph: {kind: uniform, n: 5000, look: random, lo: [-4, -4, 0.5], hi: [4, 4, 0.5]}
    sensor: {kind: planar_laser, n_rays: 100000}
    test: 1
policies:
  - id: random
