# The paper's "spectrum" figure (section "Experimental Results", Fig. 6) on our worlds:
# every built-in world in 2D and 3D, once as Hidden-Unc (reward_agg against the six
# information-gain heuristics, oracle: greedy) and once as Hidden-Con (qval_agg against
# the heuristics with their default motion penalty lambda = 0.5, oracle: GCB), 100 train
# worlds per dataset as in the paper and 20 test worlds (the paper: 10).
# How the settings were chosen: horizons (T = 20 in 2D, 10 in 3D), the budgets and the
# pose graphs (each world's default) were fixed from the worlds' sizes before any run;
# the learners run at the package defaults (5 iterations, m = 20 roll-ins, 40 trees; for
# qval_agg k = 8 actions labelled per state) and keep their best iteration by validation
# score on the last quarter of the train worlds. After this first run qval_agg's defaults
# were re-derived on validation worlds (suites/paper/defaults.yaml and qval_probe.yaml:
# m = 60, k = 16); `qval_agg_m60_k16` is qval_agg at those defaults, added then, and the
# first `qval_agg` column is kept with its settings spelled out.
name: paper_spectrum
seed: 2017
problem: {kind: hidden_unc, T: 10}
datasets:
  - name: desk_2d_unc
    world: office_desk
    dimension: 2
    problem: {kind: hidden_unc, T: 20}
    train: 100
    test: 20
  - name: desk_2d_con
    world: office_desk
    dimension: 2
    problem: {kind: hidden_con, T: 20, budget: 5.0}
    train: 100
    test: 20
  - name: forest_2d_unc
    world: forest
    dimension: 2
    problem: {kind: hidden_unc, T: 20}
    train: 100
    test: 20
  - name: forest_2d_con
    world: forest
    dimension: 2
    problem: {kind: hidden_con, T: 20, budget: 15.0}
    train: 100
    test: 20
  - name: blocks_2d_unc
    world: blocks
    dimension: 2
    problem: {kind: hidden_unc, T: 20}
    train: 100
    test: 20
  - name: blocks_2d_con
    world: blocks
    dimension: 2
    problem: {kind: hidden_con, T: 20, budget: 20.0}
    train: 100
    test: 20
  - name: lines_2d_unc
    world: parallel_lines
    dimension: 2
    problem: {kind: hidden_unc, T: 20}
    train: 100
    test: 20
  - name: lines_2d_con
    world: parallel_lines
    dimension: 2
    problem: {kind: hidden_con, T: 20, budget: 20.0}
    train: 100
    test: 20
  - name: desk_3d_unc
    world: office_desk
    dimension: 3
    problem: {kind: hidden_unc, T: 10}
    train: 100
    test: 20
  - name: desk_3d_con
    world: office_desk
    dimension: 3
    problem: {kind: hidden_con, T: 10, budget: 5.0}
    train: 100
    test: 20
  - name: forest_3d_unc
    world: forest
    dimension: 3
    problem: {kind: hidden_unc, T: 10}
    train: 100
    test: 20
  - name: forest_3d_con
    world: forest
    dimension: 3
    problem: {kind: hidden_con, T: 10, budget: 15.0}
    train: 100
    test: 20
  - name: blocks_3d_unc
    world: blocks
    dimension: 3
    problem: {kind: hidden_unc, T: 10}
    train: 100
    test: 20
  - name: blocks_3d_con
    world: blocks
    dimension: 3
    problem: {kind: hidden_con, T: 10, budget: 20.0}
    train: 100
    test: 20
  - name: lines_3d_unc
    world: parallel_lines
    dimension: 3
    problem: {kind: hidden_unc, T: 10}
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
  - id: occlusion_aware
  - id: unobserved_voxel
  - id: unobserved_entropy
  - id: rear_side_voxel
  - id: rear_side_entropy
  - id: reward_agg
    datasets: [desk_2d_unc, forest_2d_unc, blocks_2d_unc, lines_2d_unc, desk_3d_unc, forest_3d_unc, blocks_3d_unc, lines_3d_unc]
    params: {label: absolute, actions: uniform, rollin_step: drawn, features: paper}
  - id: qval_agg              # the defaults the spectrum was first run with
    datasets: [desk_2d_con, forest_2d_con, blocks_2d_con, lines_2d_con, desk_3d_con, forest_3d_con, blocks_3d_con, lines_3d_con]
    params: {rollins: 20, q_actions: 8, label: absolute, actions: uniform, rollin_step: drawn, features: paper}
  - id: qval_agg              # qval_agg's defaults re-derived on validation worlds (m = 60, k = 16)
    name: qval_agg_m60_k16
    datasets: [desk_2d_con, forest_2d_con, blocks_2d_con, lines_2d_con, desk_3d_con, forest_3d_con, blocks_3d_con, lines_3d_con]
    params: {label: absolute, actions: uniform, rollin_step: drawn, features: paper}
  - id: oracle_greedy
    datasets: [desk_2d_unc, forest_2d_unc, blocks_2d_unc, lines_2d_unc, desk_3d_unc, forest_3d_unc, blocks_3d_unc, lines_3d_unc]
  - id: oracle_gcb
    datasets: [desk_2d_con, forest_2d_con, blocks_2d_con, lines_2d_con, desk_3d_con, forest_3d_con, blocks_3d_con, lines_3d_con]
