arena:
  name: generated-o2-s0-k4
  folder: generated-o2-s0-k4
  seed: 0
  obstacles: 2
  frame:
  - 12.0
  - 4.0
  wall: 0.2
  goal_x: 1.0
  zone:
  - 2.5
  - 9.5
  block_width:
  - 0.6
  - 1.2
  block_length:
  - 1.0
  - 2.4
  free_share: 0.4
  margin: 0.05
  per_generation: 4
  starts:
  - - 10.9037
    - 2.0
    - 3.141592653589793
  - - 10.9037
    - 2.0
    - 3.391592653589793
  - - 10.9037
    - 2.0
    - 2.891592653589793
  - - 10.9037
    - 2.0
    - 3.641592653589793
  - - 10.9037
    - 2.0
    - 2.641592653589793
embedding:
  _target_: embedrl.embedding.identity.Identity
  dim: 72
policy:
  kind: ibp
  n_instances: 5
es:
  kind: cma
  x0: 0.5
  sigma0: 0.25
  popsize: null
sim:
  radius: 0.3
  max_range: 1.5
  dt: 0.05
  speed_free: 0.5
  speed_sensing: 0.2
  max_steps: 10000
collect:
  arena: collect
  robots: 64
  pool: 30000
  n_d: 3000
  hold_min: 0.5
  hold_max: 2.0
  seed: 0
  sensors: 72
engine:
  kind: auto
  cached: 64
  laps: skip
  lap_fire_margin: 0.01
online:
  mode: 'off'
  every: 5
  fresh: 300
faults:
  kind: none
  p: 0.0
  k: null
  sigma: 0.0
logger:
  kind: none
sensors: 72
dim: 2
runs: 20
max_evals: 500
seed: 0
device: cpu
objective: mean_best
method: IBP.72
paper_grid: false
sweep_name: generalization
