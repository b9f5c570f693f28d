# expect: policies[0].id: is not a Policy or Learner class (got 'os:system')
name: bad
seed: 1
problem: {kind: hidden_unc, T: 3}
datasets:
  - {name: lines, world: parallel_lines, dimension: 2, pose_graph: {kind: uniform, n: 10}, train: 1, test: 2}
policies: [{id: "os:system", params: {command: "touch /tmp/owned_by_suite"}}]
