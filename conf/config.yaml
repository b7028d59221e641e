# embedrl: one experiment = one arena, one embedding, one sensor count, `runs` CMA-ES runs.
defaults:
  - arena: two_obstacles
  - embedding: isomap
  - policy: ibp
  - es: cma
  - sim: default
  - collect: default
  - engine: default
  - online: "off"
  - faults: none
  - logger: none
  - _self_

sensors: 72          # sonars used by the policy: a divisor of collect.sensors (72: 72, 24, 12, 6, 4, 3)
dim: 2               # embedding dimension (identity: ignored, = sensors)
runs: 3              # independent runs of the optimizer es (each (seed, run) has a stream of its own)
max_evals: 72        # fitness evaluations per run (each = 5 examinations); the paper: ~10^3
seed: 0
device: cpu          # or cuda
# the same bytes on any x86-64 CPU with AVX2 (docs/reproducibility.md): the mode this process
# started in (true unless started with portable=false or EMBEDRL_PORTABLE=0)
portable: ${portable_mode:}
objective: mean_best # what a run returns to an optimizing sweeper: mean_best, median_best, mean_last_best

# Paper-style name of the condition: IBP.72, Isomap.24.2, KernelPCA.12.5, <plugin>.S.D, Alloc.k;
# +native where the embedding's own map replaces the paper's translation; +pgpe (the optimizer)
# where es is not the paper's cma; +collect<seed> where a reduction's readings are not collection 0;
# +of<count> where they come from a collection robot of another count than 72 (collect.sensors)
method: ${method:${hydra:runtime.choices.embedding},${sensors},${dim},${policy.kind},${oc.select:policy.k,0},${online.mode},${oc.select:faults.kind,none},${oc.select:faults.p,0},${oc.select:faults.k,null},${oc.select:faults.sigma,0},${oc.select:embedding.projection,line},${oc.select:es.kind,cma},${oc.select:collect.seed,0},${oc.select:collect.sensors,72}}
paper_grid: false    # +experiment=paper sets it: jobs outside the paper's Table I are skipped
sweep_name: sweep    # multirun/<sweep_name>/ holds a sweep's jobs

hydra:
  # One folder per condition, independent of the time of day: the same command finds
  # the same folder again, so a stopped run resumes instead of starting over.
  run:
    dir: outputs/${arena_folder:}/${method}/seed${seed}
  sweep:
    dir: multirun/${sweep_name}
    subdir: ${arena_folder:}/${method}/seed${seed}
  job:
    name: embedrl
    chdir: false
  help:
    app_name: embedrl
    header: |
      embedrl: evolutionary robot learning with manifold embeddings.
      One experiment: an arena, an embedding of the sonar readings, `runs` CMA-ES runs of an
      Instance-Based Policy.  Results go to hydra.run.dir (metrics.csv, checkpoint.pkl,
      best_genomes.csv, learning_curve.png, trajectories.png); the same command resumes.
    footer: |
      Examples:
        python -m embedrl embedding=isomap sensors=24 dim=2
        python -m embedrl embedding=identity sensors=6 arena=two_obstacles runs=20 max_evals=1000
        python -m embedrl -m embedding=isomap,kpca sensors=72,24,12,6 dim=2,5,10
        python -m embedrl es=pgpe embedding=identity     # another optimizer (conf/es)
        python -m embedrl +experiment=paper              # the paper's whole grid (a sweep)
      Use --cfg job to see the composed config, --hydra-help for Hydra's own options.
    template: |
      ${hydra.help.header}
      == Configuration groups (group=option) ==
      $APP_CONFIG_GROUPS
      == Main keys (key=value) ==
      sensors    sonars the policy sees: a divisor of collect.sensors (72: 72, 24, 12, 6, 4, 3 in the paper)
      dim        embedding dimension (2, 5, 10 in the paper; identity ignores it)
      runs       independent optimizer runs       max_evals  fitness evaluations per run
      seed       run r: SeedSequence(seed) child r  device     cpu or cuda
      portable   true: the same bytes on any x86-64 CPU with AVX2 (libraries pinned); false: this CPU's own code
      Any key of the composed config can be set too: es.sigma0=0.3, sim.max_steps=5000,
      embedding.n_neighbors=12, collect.n_d=2000, engine.kind=reference, ...

      ${hydra.help.footer}
