arena:
  name: one_obstacle
  goal_x: 1.0
  rects:
  - - -0.2
    - -0.2
    - 12.2
    - 0.0
  - - -0.2
    - 4.0
    - 12.2
    - 4.2
  - - -0.2
    - 0.0
    - 0.0
    - 4.0
  - - 12.0
    - 0.0
    - 12.2
    - 4.0
  - - 5.5
    - 1.4
    - 6.5
    - 2.6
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
  _target_: embedrl.embedding.isomap.Isomap
  dim: 2
  n_neighbors: 10
  eigen_solver: auto
  path_method: auto
  method: exact
  landmarks: 1000
  projection: line
  neighbors: exact
  clip_alpha: false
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
runs: 4
max_evals: 24
seed: 0
device: cpu
portable: true
objective: mean_best
method: Isomap.72.2
paper_grid: false
sweep_name: sweep
