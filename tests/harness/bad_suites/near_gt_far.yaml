# expect: near (5.0) must be less than far (4.0)
name: bad
seed: 1
problem: {kind: hidden_unc, T: 3}
sensor: {kind: depth_camera, near: 5.0, far: 4.0}
datasets:
  - {name: desk, world: office_desk, test: 1}
policies: [{id: random}]
