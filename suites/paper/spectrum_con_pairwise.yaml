# The spectrum's Hidden-Con datasets (suites/paper/spectrum.yaml and spectrum_con.yaml: same
# names, root seed, train and test worlds) with qval_agg at its package default, the
# protocol the learner ladder chose on validation worlds at three seeds per rung
# (suites/paper/learner_ladder_q.yaml, docs/results/paper/learner_ladder/LADDER.md:
# pairwise labels, stratified labelled actions with the oracle's own, the labelled step
# among the states reached, the extended features; m = 60, k = 16), against the six
# information-gain heuristics, each with its motion penalty lambda chosen on the
# validation part of the train split (the last quarter) among 0.25, 0.5 (the default) and
# 1.0, as in spectrum_con.yaml (the same worlds and seeds, so the same choices and
# scores). It is its own suite so that it runs in one sitting without re-running
# spectrum_con.yaml's other learners and its hallucinating oracle. How the settings were
# chosen: the datasets, horizons and budgets are the spectrum's; the learner's protocol by
# the ladder's rule, on the ladder's validation worlds; no setting was chosen from a
# test-split result.
# The learner is trained 5 times (seeds: 5, a seed per replicate derived from the root
# seed), so that its verdicts hold across retraining: the number was fixed before the run.
name: paper_spectrum_con_pairwise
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
  - id: qval_agg              # its package default: pairwise labels
    seeds: 5
  - id: oracle_gcb
