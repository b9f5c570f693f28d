# expect: belief.ig_rays (99,856) x pose_graph.n (400)
name: bad
seed: 1
problem: {kind: hidden_unc, T: 3}
belief: {ig_rays: [316, 316]}
datasets:
  - name: desk
    world: office_desk
    pose_graph: {kind: dome, n: 400, radius: 1.3}
    test: 1
policies:
  - id: random
