# The paper's Fig. 3 (section "Experimental Results", 2D exploration) at the paper's scale:
# Hidden-Unc, 2D binary worlds, T = 30, |A| = 300 uniform nodes with random headings and
# the simulated 180-degree laser, 100 train / 100 test worlds per dataset, reward_agg for
# 10 iterations (the paper's N) against reward_ft, the six information-gain heuristics, the
# floor baselines and the clairvoyant greedy oracle, and the hallucinating oracle (a
# belief-only reference, not a competitor: a bank of 50 train worlds), whose column splits
# the greedy oracle's lead over the learners into information and features (compare.md's
# gap table).
# How the settings were chosen: T, |A|, the split sizes and N are the paper's. The paper
# does not give m (roll-ins per iteration) nor the forest's size; they are the package
# defaults (m = 20, 40 trees, min_samples_leaf 5), fixed before this suite was run and not
# changed after looking at any result. reward_agg keeps its best iteration by validation
# score on the last quarter of the train worlds; nothing trained sees a test world. The
# hallucinating oracle runs at its package defaults, fixed before it ran here. Each learner
# is trained 5 times (seeds: 5, a seed per replicate derived from the root seed), so that its
# verdicts hold across retraining: the number was fixed before the run.
name: paper_fig3_2d
seed: 2017
problem: {kind: hidden_unc, T: 30}
datasets:
  - name: parallel_lines
    world: parallel_lines
    dimension: 2
    pose_graph: {kind: uniform, n: 300, look: random, lo: [-4.5, -4.5, 0.5], hi: [4.5, 4.5, 0.5]}
    train: 100
    test: 100
  - name: distributed_blocks
    world: blocks
    dimension: 2
    pose_graph: {kind: uniform, n: 300, look: random, lo: [-4.0, -4.0, 0.5], hi: [4.0, 4.0, 0.5]}
    train: 100
    test: 100
policies:
  - id: random
  - id: lawnmower
  - id: average_entropy
  - id: occlusion_aware
  - id: unobserved_voxel
  - id: unobserved_entropy
  - id: rear_side_voxel
  - id: rear_side_entropy
  - id: reward_agg
    params: {iterations: 10, label: absolute, actions: uniform, rollin_step: drawn, features: paper}
    seeds: 5
  - id: reward_ft
    params: {label: absolute, actions: uniform, rollin_step: drawn, features: paper}
    seeds: 5
  - id: oracle_hallucinating
  - id: oracle_greedy
report:
  compare:
    - [reward_agg, rear_side_voxel]
    - [reward_agg, average_entropy]
    - [reward_agg, unobserved_voxel]
    - [reward_agg, reward_ft]
    - [rear_side_voxel, average_entropy]
