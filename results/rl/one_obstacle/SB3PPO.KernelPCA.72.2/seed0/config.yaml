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
  _target_: embedrl.embedding.kpca.KernelPCA
  dim: 2
  kernel: rbf
  gamma: null
  degree: 3
  eigen_solver: auto
  random_state: 0
  projection: line
  neighbors: exact
  clip_alpha: false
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
rl:
  library: sb3
  name: SB3PPO
  updates: 150
  frames_per_batch: 2048
  envs: 32
  epochs: 4
  minibatch: 256
  lr: 0.0003
  gamma: 0.995
  lmbda: 0.95
  clip: 0.2
  entropy: 0.001
  max_grad_norm: 1.0
  hidden: 64
  reward: progress
  progress: 0.1
  max_steps: 1000
  eval_every: 25
logger:
  kind: none
sensors: 72
dim: 2
runs: 3
seed: 0
device: cpu
method: SB3PPO.KernelPCA.72.2
sweep_name: rl
