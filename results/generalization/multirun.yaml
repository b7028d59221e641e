hydra:
  run:
    dir: outputs/${arena_folder:}/${method}/seed${seed}
  sweep:
    dir: results/generalization
    subdir: ${arena_folder:}/${method}/seed${seed}
  launcher:
    _target_: hydra._internal.core_plugins.basic_launcher.BasicLauncher
  sweeper:
    _target_: hydra._internal.core_plugins.basic_sweeper.BasicSweeper
    max_batch_size: null
    params:
      arena: generated_k4,two_obstacles
      +condition: isomap72_2,isomap24_2,kpca72_2,ibp72,ibp24,ibp6,isomap72_2_align
  help:
    app_name: embedrl
    header: 'embedrl: evolutionary robot learning with manifold embeddings.

      One experiment: an arena, an embedding of the sonar readings, `runs` CMA-ES
      runs of an

      Instance-Based Policy.  Results go to hydra.run.dir (metrics.csv, checkpoint.pkl,

      best_genomes.csv, learning_curve.png, trajectories.png); the same command resumes.

      '
    footer: "Examples:\n  python -m embedrl embedding=isomap sensors=24 dim=2\n  python\
      \ -m embedrl embedding=identity sensors=6 arena=two_obstacles runs=20 max_evals=1000\n\
      \  python -m embedrl -m embedding=isomap,kpca sensors=72,24,12,6 dim=2,5,10\n\
      \  python -m embedrl es=pgpe embedding=identity     # another optimizer (conf/es)\n\
      \  python -m embedrl +experiment=paper              # the paper's whole grid\
      \ (a sweep)\nUse --cfg job to see the composed config, --hydra-help for Hydra's\
      \ own options.\n"
    template: '${hydra.help.header}

      == Configuration groups (group=option) ==

      $APP_CONFIG_GROUPS

      == Main keys (key=value) ==

      sensors    sonars the policy sees: a divisor of collect.sensors (72: 72, 24,
      12, 6, 4, 3 in the paper)

      dim        embedding dimension (2, 5, 10 in the paper; identity ignores it)

      runs       independent optimizer runs       max_evals  fitness evaluations per
      run

      seed       run r: SeedSequence(seed) child r  device     cpu or cuda

      Any key of the composed config can be set too: es.sigma0=0.3, sim.max_steps=5000,

      embedding.n_neighbors=12, collect.n_d=2000, engine.kind=reference, ...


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
    hydra: []
    task:
    - +experiment=generalization
  job:
    name: embedrl
    chdir: false
    override_dirname: +experiment=generalization
    id: ???
    num: ???
    config_name: config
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
    cwd: /tmp/runs
    config_sources:
    - path: hydra.conf
      schema: pkg
      provider: hydra
    - path: /tmp/runs/conf
      schema: file
      provider: main
    - path: /tmp/runs/plugins/laplacian
      schema: file
      provider: embedrl-plugin
    - path: /tmp/runs/plugins/lle
      schema: file
      provider: embedrl-plugin
    - path: /tmp/runs/plugins/pca
      schema: file
      provider: embedrl-plugin
    - path: ''
      schema: structured
      provider: schema
    output_dir: ???
    choices:
      experiment: generalization
      logger: none
      faults: none
      online: 'off'
      engine: default
      collect: default
      sim: default
      es: cma
      policy: ibp
      embedding: isomap
      arena: two_obstacles
      hydra/env: default
      hydra/callbacks: null
      hydra/job_logging: default
      hydra/hydra_logging: default
      hydra/hydra_help: default
      hydra/help: default
      hydra/sweeper: basic
      hydra/launcher: basic
      hydra/output: default
  verbose: false
arena:
  name: two_obstacles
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
  - - 7.4
    - 0.0
    - 8.2
    - 2.2
  - - 3.6
    - 1.8
    - 4.4
    - 4.0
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
runs: 20
max_evals: 500
seed: 0
device: cpu
objective: mean_best
method: ${method:${hydra:runtime.choices.embedding},${sensors},${dim},${policy.kind},${oc.select:policy.k,0},${online.mode},${oc.select:faults.kind,none},${oc.select:faults.p,0},${oc.select:faults.k,null},${oc.select:faults.sigma,0},${oc.select:embedding.projection,line},${oc.select:es.kind,cma},${oc.select:collect.seed,0},${oc.select:collect.sensors,72}}
paper_grid: false
sweep_name: generalization
