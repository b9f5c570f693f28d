# Which training protocol gives the learners their best? A validation-only study, fixed
# before it ran: the learners' options are added one at a time (a ladder), each rung
# trained on the same 160 train worlds per dataset and scored on the last quarter of them
# (40 validation worlds, the learner's own validation rule: its best iteration's mean final
# reward). The one test world per dataset exists because a suite needs one; it is not part
# of this study and is not read. The datasets are the spectrum's 2D settings and its 3D
# desk, as the spectrum defines them (same names and root seed: the first 100 train worlds
# are the spectrum's own train worlds, the validation worlds are not among them).
#
# Rungs (docs/policies.md, "How the learners are trained"):
#   *_0_paper     the paper's protocol as first built (absolute labels, uniform labelled
#                 actions, t drawn before the roll-in, the paper's 15 features)
#   *_1_labels    + labels minus the state's mean (label: advantage)
#   q_2_actions   + the oracle's action, the heuristics' best and the nearest among the
#                 k labelled (actions: stratified; the one-step reward labels all already)
#   *_3_rollins   + the labelled step drawn among the states the roll-in reaches
#   *_4_features  + the extended feature set
#   *_4_rank      the last rung with within-state rank labels (label: rank)
#   *_5_pairwise  the last rung learning to rank: the pairwise reduction (label: pairwise,
#                 the regressor fit on pairs of a state's actions, actions ranked by wins)
# This suite holds qval_agg's rungs on the Hidden-Con datasets; learner_ladder_r.yaml holds
# the other learner's. They are two suites so that each finishes in one sitting; a model's
# training seed is derived from the root seed, the dataset, the rung's name and the
# replicate, never from the suite's name, so the split changes no model.
# Every rung is trained 3 times (seeds: 3, replicate 0 with the seed a single model had),
# so that a rung's gain is measured against the spread of retraining.
# Selection rule, fixed before the run: for each learner, a rung's score on one replicate
# is its validation score averaged over the learner's datasets; its gain over the current
# default (q_4_rank for qval_agg, r_1_labels for reward_agg) is the difference of the
# means over replicates, with a 95% Welch interval across the replicates. The default
# changes only to a rung whose gain interval excludes 0 above it (among several, the
# highest mean gain). A rung whose mean gain exceeds 0.002 but whose interval holds 0 is
# close: it and the default are trained 5 times (seeds: 5) and the rule applied again.
name: paper_learner_ladder_q
seed: 2017
problem: {kind: hidden_con, T: 20, budget: 5.0}
datasets:
  - name: desk_2d_con
    world: office_desk
    dimension: 2
    problem: {kind: hidden_con, T: 20, budget: 5.0}
    train: 160
    test: 1
  - name: forest_2d_con
    world: forest
    dimension: 2
    problem: {kind: hidden_con, T: 20, budget: 15.0}
    train: 160
    test: 1
  - name: blocks_2d_con
    world: blocks
    dimension: 2
    problem: {kind: hidden_con, T: 20, budget: 20.0}
    train: 160
    test: 1
  - name: lines_2d_con
    world: parallel_lines
    dimension: 2
    problem: {kind: hidden_con, T: 20, budget: 20.0}
    train: 160
    test: 1
  - name: desk_3d_con
    world: office_desk
    dimension: 3
    problem: {kind: hidden_con, T: 10, budget: 5.0}
    train: 160
    test: 1
policies:
  - id: qval_agg
    name: q_0_paper
    seeds: 3
    datasets: [desk_2d_con, forest_2d_con, blocks_2d_con, lines_2d_con, desk_3d_con]
    params: {label: absolute, actions: uniform, rollin_step: drawn, features: paper}
  - id: qval_agg
    name: q_1_labels
    seeds: 3
    datasets: [desk_2d_con, forest_2d_con, blocks_2d_con, lines_2d_con, desk_3d_con]
    params: {label: advantage, actions: uniform, rollin_step: drawn, features: paper}
  - id: qval_agg
    name: q_2_actions
    seeds: 3
    datasets: [desk_2d_con, forest_2d_con, blocks_2d_con, lines_2d_con, desk_3d_con]
    params: {label: advantage, actions: stratified, rollin_step: drawn, features: paper}
  - id: qval_agg
    name: q_3_rollins
    seeds: 3
    datasets: [desk_2d_con, forest_2d_con, blocks_2d_con, lines_2d_con, desk_3d_con]
    params: {label: advantage, actions: stratified, rollin_step: reached, features: paper}
  - id: qval_agg
    name: q_4_features
    seeds: 3
    datasets: [desk_2d_con, forest_2d_con, blocks_2d_con, lines_2d_con, desk_3d_con]
    params: {label: advantage, actions: stratified, rollin_step: reached, features: extended}
  - id: qval_agg
    name: q_4_rank
    seeds: 3
    datasets: [desk_2d_con, forest_2d_con, blocks_2d_con, lines_2d_con, desk_3d_con]
    params: {label: rank, actions: stratified, rollin_step: reached, features: extended}
  - id: qval_agg
    name: q_5_pairwise
    seeds: 3
    datasets: [desk_2d_con, forest_2d_con, blocks_2d_con, lines_2d_con, desk_3d_con]
    params: {label: pairwise, actions: stratified, rollin_step: reached, features: extended}
