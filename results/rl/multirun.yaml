hydra:
  run:
    dir: outputs/rl/${hydra:runtime.choices.arena}/${method}/seed${seed}
  sweep:
    dir: results/rl
    subdir: ${hydra:runtime.choices.arena}/${method}/seed${seed}
  launcher:
    _target_: hydra_plugins.hydra_joblib_launcher.joblib_launcher.JoblibLauncher
    n_jobs: 2
    backend: null
    prefer: processes
    require: null
    verbose: 0
    timeout: null
    pre_dispatch: 2*n_jobs
    batch_size: auto
    temp_folder: null
    max_nbytes: null
    mmap_mode: r
  sweeper:
    _target_: hydra._internal.core_plugins.basic_sweeper.BasicSweeper
    max_batch_size: null
    params:
      arena: one_obstacle,two_obstacles
      +condition: ibp72,ibp24,ibp6,isomap72_2,kpca72_2
  help:
    app_name: ${hydra.job.name}
    header: '${hydra.help.app_name} is powered by Hydra.

      '
    footer: 'Powered by Hydra (https://hydra.cc)

      Use --hydra-help to view Hydra specific help

      '
    template: '${hydra.help.header}

      == Configuration groups ==

      Compose your configuration from those groups (group=option)


      $APP_CONFIG_GROUPS


      == Config ==

      Override anything in the config (foo.bar=value)


      $CONFIG


      ${hydra.help.footer}

      '
  hydra_help:
    template: 'Hydra (${hydra.runtime.version})

      See https://hydra.cc for more info.


      == Flags ==

      $FLAGS_HELP


      == Configuration groups ==

      Compose your configuration from those groups (For example, append hydra/job_logging=disabled
      to command line)


      $HYDRA_CONFIG_GROUPS


      Use ''--cfg hydra'' to Show the Hydra config.

      '
    hydra_help: ???
  hydra_logging:
    version: 1
    formatters:
      simple:
        format: '[%(asctime)s][HYDRA] %(message)s'
    handlers:
      console:
        class: logging.StreamHandler
        formatter: simple
        stream: ext://sys.stdout
    root:
      level: INFO
      handlers:
      - console
    loggers:
      logging_example:
        level: DEBUG
    disable_existing_loggers: false
  job_logging:
    version: 1
    formatters:
      simple:
        format: '[%(asctime)s][%(name)s][%(levelname)s] - %(message)s'
    handlers:
      console:
        class: logging.StreamHandler
        formatter: simple
        stream: ext://sys.stdout
      file:
        class: logging.FileHandler
        formatter: simple
        filename: ${hydra.runtime.output_dir}/${hydra.job.name}.log
    root:
      level: INFO
      handlers:
      - console
      - file
    disable_existing_loggers: false
  env: {}
  mode: MULTIRUN
  searchpath: []
  callbacks: {}
  output_subdir: .hydra
  overrides:
    hydra:
    - hydra/launcher=joblib
    - hydra.launcher.n_jobs=2
    task:
    - +experiment=rl
  job:
    name: embedrl-rl
    chdir: false
    override_dirname: +experiment=rl
    id: ???
    num: ???
    config_name: ppo
    env_set: {}
    env_copy: []
    config:
      override_dirname:
        kv_sep: '='
        item_sep: ','
        exclude_keys: []
  runtime:
    version: 1.3.8
    version_base: '1.3'
    cwd: /work/rlrun
    config_sources:
    - path: hydra.conf
      schema: pkg
      provider: hydra
    - path: /work/rlrun/conf
      schema: file
      provider: main
    - path: /work/rlrun/plugins/laplacian
      schema: file
      provider: embedrl-plugin
    - path: /work/rlrun/plugins/lle
      schema: file
      provider: embedrl-plugin
    - path: /work/rlrun/plugins/pca
      schema: file
      provider: embedrl-plugin
    - path: ''
      schema: structured
      provider: schema
    output_dir: ???
    choices:
      experiment: rl
      logger: none
      rl: default
      collect: default
      sim: default
      embedding: isomap
      arena: one_obstacle
      hydra/env: default
      hydra/callbacks: null
      hydra/job_logging: default
      hydra/hydra_logging: default
      hydra/hydra_help: default
      hydra/help: default
      hydra/sweeper: basic
      hydra/launcher: joblib
      hydra/output: default
  verbose: false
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
  dim: ${dim}
  n_neighbors: 10
  eigen_solver: auto
  path_method: auto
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
method: PPO.${method:${hydra:runtime.choices.embedding},${sensors},${dim}}
sweep_name: rl
