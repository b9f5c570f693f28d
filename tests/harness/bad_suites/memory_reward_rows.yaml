# expect: policies[0].params: training would need about
# the one-step reward labels every feasible node of a roll-in: rows grow with the nodes
name: bad
seed: 1
problem: {kind: hidden_unc, T: 5}
datasets:
  - {name: lines, world: parallel_lines, dimension: 2, pose_graph: {kind: uniform, n: 5000}, train: 2, test: 1}
policies:
  - id: reward_agg
    params: {iterations: 100, rollins: 2000}
