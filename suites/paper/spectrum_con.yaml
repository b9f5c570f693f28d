# The spectrum's Hidden-Con datasets (suites/paper/spectrum.yaml: same names, root seed,
# train and test worlds) with qval_agg at the training protocol the learner ladder chose
# on validation worlds at one seed per rung (suites/paper/learner_ladder_q.yaml: rank labels,
# spelled out below since with three seeds per rung the ladder chose pairwise labels;
# stratified labelled actions with the oracle's own, the labelled step among the states
# reached, the extended features; m = 60, k = 16), against qval_agg with the paper's protocol as first built and
# qval_ft (ForwardTraining: one forest per step, m = 20 roll-ins per step, its package
# default) with the ladder's labels, labelled actions, features and k = 16, not re-tuned,
# the six information-gain heuristics, each with its motion penalty lambda chosen on the
# validation part of the train split (the last quarter) among 0.25, 0.5 (the default) and
# 1.0, and the hallucinating oracle (a belief-only reference: a bank of 50 train worlds,
# its package defaults, fixed before it ran; on Hidden-Con it takes the expected GCB
# reward-to-go over the 4 heaviest bank worlds for 8 candidates, half of largest expected
# one-step gain and half of largest expected gain per metre), whose column splits the GCB
# oracle's lead over the learners into information and features (compare.md's gap
# table). How the settings were chosen: the datasets, horizons and budgets are the
# spectrum's; the learner's protocol by the ladder's rule, on the ladder's validation
# worlds; no setting was chosen from a test-split result.
# Every learner is trained 5 times (seeds: 5, a seed per replicate derived from the root
# seed), so that its verdicts hold across retraining: the number was fixed before the run.
name: paper_spectrum_con
seed: 2017
problem: {kind: hidden_con, T: 20, budget: 5.0}
datasets:
  - name: desk_2d_con
    world: office_desk
    dimension: 2
    problem: {kind: hidden_con, T: 20, budget: 5.0}
    train: 100
    test: 20
  - name: forest_2d_con
    world: forest
    dimension: 2
    problem: {kind: hidden_con, T: 20, budget: 15.0}
    train: 100
    test: 20
  - name: blocks_2d_con
    world: blocks
    dimension: 2
    problem: {kind: hidden_con, T: 20, budget: 20.0}
    train: 100
    test: 20
  - name: lines_2d_con
    world: parallel_lines
    dimension: 2
    problem: {kind: hidden_con, T: 20, budget: 20.0}
    train: 100
    test: 20
  - name: desk_3d_con
    world: office_desk
    dimension: 3
    problem: {kind: hidden_con, T: 10, budget: 5.0}
    train: 100
    test: 20
  - name: forest_3d_con
    world: forest
    dimension: 3
    problem: {kind: hidden_con, T: 10, budget: 15.0}
    train: 100
    test: 20
  - name: blocks_3d_con
    world: blocks
    dimension: 3
    problem: {kind: hidden_con, T: 10, budget: 20.0}
    train: 100
    test: 20
  - name: lines_3d_con
    world: parallel_lines
    dimension: 3
    problem: {kind: hidden_con, T: 10, budget: 20.0}
    train: 100
    test: 20
policies:
  - id: random
  - id: average_entropy
    params: {lambda: [0.25, 0.5, 1.0]}
  - id: occlusion_aware
    params: {lambda: [0.25, 0.5, 1.0]}
  - id: unobserved_voxel
    params: {lambda: [0.25, 0.5, 1.0]}
  - id: unobserved_entropy
    params: {lambda: [0.25, 0.5, 1.0]}
  - id: rear_side_voxel
    params: {lambda: [0.25, 0.5, 1.0]}
  - id: rear_side_entropy
    params: {lambda: [0.25, 0.5, 1.0]}
  - id: qval_agg              # the paper's protocol as first built, m = 60, k = 16
    name: qval_agg_paper
    params: {label: absolute, actions: uniform, rollin_step: drawn, features: paper}
    seeds: 5
  - id: qval_agg              # the protocol the ladder chose at one seed per rung
    params: {label: rank}
    seeds: 5
  - id: qval_ft               # ForwardTraining with the ladder's labels, actions and features
    params: {q_actions: 16, label: rank, actions: stratified, features: extended}
    seeds: 5
  - id: oracle_hallucinating
  - id: oracle_gcb
