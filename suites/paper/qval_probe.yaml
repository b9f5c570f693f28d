# Why does qval_agg lose to the heuristics on most Hidden-Con datasets of the spectrum?
# A validation-only study (the last quarter of each dataset's train worlds; the one test
# world per dataset exists because a suite needs one, and was not read): more roll-ins
# per iteration (m in {20, 60}) and more actions labelled per state (k in {8, 16}) on two
# of the spectrum's 2D Hidden-Con settings (their first 40 train worlds).
name: paper_qval_probe
seed: 2017
problem: {kind: hidden_con, T: 20, budget: 20.0}
datasets:
  - name: blocks_2d_con
    world: blocks
    dimension: 2
    train: 40
    test: 1
  - name: lines_2d_con
    world: parallel_lines
    dimension: 2
    train: 40
    test: 1
policies:
  - id: qval_agg
    params: {rollins: [20, 60], q_actions: [8, 16], label: absolute, actions: uniform, rollin_step: drawn, features: paper}
