# spectrum.yaml's Poisson-forest datasets with Isler et al.'s metric semantics (belief:
# {semantics: rpg_ig}), heuristics only, to see whether the choice changes the forest
# verdict of CLAIMS.md ("Average Entropy performs best on the Poisson forest"). Same
# worlds (same seed and dataset names); learners left out (they would need retraining).
name: paper_spectrum_forest_rpg_ig
seed: 2017
problem: {kind: hidden_unc, T: 10}
datasets:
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
policies:
  - id: random
  - id: average_entropy
  - id: occlusion_aware
  - id: unobserved_voxel
  - id: unobserved_entropy
  - id: rear_side_voxel
  - id: rear_side_entropy
  - id: oracle_greedy
    datasets: [forest_2d_unc, forest_3d_unc]
  - id: oracle_gcb
    datasets: [forest_2d_con, forest_3d_con]
belief: {semantics: rpg_ig}
