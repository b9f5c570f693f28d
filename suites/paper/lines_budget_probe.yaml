# Why is qval_agg below the heuristics on the budgeted 2D parallel lines, and what mends it?
# A validation-only study, fixed before it ran. scripts/diagnose_budget.py, on the last
# quarter of the spectrum's lines_2d_con train split (25 validation worlds no learner
# rolled in on), found the learner travel-averse: its moves are 0.1-0.4 m shorter than the
# clairvoyant oracle's at the oracle's own states (most in the third quarter of the
# horizon), it ends with 5-9% of the budget unspent (the oracle and the tuned Average
# Entropy spend 97%), and it covers both walls' faces alike (no face is missed). Its
# extended features' heuristic scores use lambda = 0.5, the heuristics' default, where the
# heuristics' own validation chose 0.25 on this dataset. The candidates: that lambda at
# 0.5 (the package default), 0.25 and 0 (no motion penalty in the score columns; the
# distance columns stay), 5 training seeds each, on the same 100 train worlds as the
# spectrum (same dataset name and root seed), each scored by the learner's own rule (its
# best iteration's mean final reward on the 25 validation worlds).
# Selection rule: the candidate with the highest mean validation score over its 5 seeds
# replaces the default on this dataset only if its gain over lambda = 0.5 has a 95%
# interval across seeds (Welch) that excludes 0. The one test world exists because a suite
# needs one; it is not part of this study and is not read. The learner's other options
# are the ladder's one-seed choice (rank labels, spelled out below).
name: paper_lines_budget_probe
seed: 2017
problem: {kind: hidden_con, T: 20, budget: 20.0}
datasets:
  - name: lines_2d_con
    world: parallel_lines
    dimension: 2
    problem: {kind: hidden_con, T: 20, budget: 20.0}
    train: 100
    test: 1
policies:
  - id: qval_agg
    params: {label: rank}
    seeds: 5
  - id: qval_agg
    name: qval_agg_l025
    params: {label: rank, lambda: 0.25}
    seeds: 5
  - id: qval_agg
    name: qval_agg_l0
    params: {label: rank, lambda: 0.0}
    seeds: 5
report: {snapshots: []}
