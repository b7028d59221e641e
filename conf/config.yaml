# embedrl: one experiment = one arena, one embedding, one sensor count, `runs` CMA-ES runs.
defaults:
  - arena: one_obstacle
  - embedding: isomap
  - sim: default
  - collect: default
  - _self_

sensors: 72          # sonars used by the policy: 72, 24, 12, 6, 4 or 3 (divisors of 72)
dim: 2               # embedding dimension (identity: ignored, = sensors)
seed: 0
device: cpu          # or cuda
