# The spectrum's Hidden-Unc datasets (suites/paper/spectrum.yaml: same names, root seed,
# train and test worlds) with reward_agg at the training protocol the learner ladder chose
# on validation worlds (suites/paper/learner_ladder_r.yaml: advantage labels, every feasible
# action labelled by the one-step reward, the paper's features), against reward_agg with
# the paper's protocol as first built, reward_agg with the extended features (the same
# labels; a column of its own so the two feature sets can be compared), reward_ft
# (ForwardTraining) at the package defaults, and the six information-gain heuristics
# (lambda = 0: no budget), and the hallucinating oracle (a belief-only reference: a bank of
# 50 train worlds, its package defaults, fixed before it ran), whose column splits the
# greedy oracle's lead over the learners into information and features (compare.md's gap
# table). How the settings were chosen: the datasets and horizons are the
# spectrum's; the learner's protocol by the ladder's rule, on the ladder's validation
# worlds; no setting was chosen from a test-split result.
# Every learner is trained 5 times (seeds: 5, a seed per replicate derived from the root
# seed), so that its verdicts hold across retraining: the number was fixed before the run.
name: paper_spectrum_unc
seed: 2017
problem: {kind: hidden_unc, T: 10}
datasets:
  - name: desk_2d_unc
    world: office_desk
    dimension: 2
    problem: {kind: hidden_unc, T: 20}
    train: 100
    test: 20
  - name: forest_2d_unc
    world: forest
    dimension: 2
    problem: {kind: hidden_unc, T: 20}
    train: 100
    test: 20
  - name: blocks_2d_unc
    world: blocks
    dimension: 2
    problem: {kind: hidden_unc, T: 20}
    train: 100
    test: 20
  - name: lines_2d_unc
    world: parallel_lines
    dimension: 2
    problem: {kind: hidden_unc, T: 20}
    train: 100
    test: 20
  - name: desk_3d_unc
    world: office_desk
    dimension: 3
    problem: {kind: hidden_unc, T: 10}
    train: 100
    test: 20
  - name: forest_3d_unc
    world: forest
    dimension: 3
    problem: {kind: hidden_unc, T: 10}
    train: 100
    test: 20
  - name: blocks_3d_unc
    world: blocks
    dimension: 3
    problem: {kind: hidden_unc, T: 10}
    train: 100
    test: 20
  - name: lines_3d_unc
    world: parallel_lines
    dimension: 3
    problem: {kind: hidden_unc, T: 10}
    train: 100
    test: 20
policies:
  - id: random
  - id: average_entropy
  - id: occlusion_aware
  - id: unobserved_voxel
  - id: unobserved_entropy
  - id: rear_side_voxel
  - id: rear_side_entropy
  - id: reward_agg            # the paper's protocol as first built
    name: reward_agg_paper
    params: {label: absolute, actions: uniform, rollin_step: drawn, features: paper}
    seeds: 5
  - id: reward_agg            # the package defaults: the protocol the ladder chose
    seeds: 5
  - id: reward_agg            # the chosen protocol with the extended features
    name: reward_agg_extended
    params: {features: extended}
    seeds: 5
  - id: reward_ft
    seeds: 5
  - id: oracle_hallucinating
  - id: oracle_greedy
