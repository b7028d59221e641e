# python -m embedrl.rl: PPO on the same robots and inputs as the evolution app (the arena,
# embedding, sim and collect groups are shared), with its own rl group.
defaults:
  - arena: one_obstacle
  - embedding: isomap
  - sim: default
  - collect: default
  - rl: default
  - logger: none
  - _self_

sensors: 72
dim: 2
runs: 3              # independent PPO runs, one after the other (run r: SeedSequence(seed) child r)
seed: 0
device: cpu
method: ${rl.name}.${method:${hydra:runtime.choices.embedding},${sensors},${dim},ibp,0,off,none,0,null,0,line,cma,${oc.select:collect.seed,0},${oc.select:collect.sensors,72}}
sweep_name: rl

hydra:
  run:
    dir: outputs/rl/${arena_folder:}/${method}/seed${seed}
  sweep:
    dir: multirun/${sweep_name}
    subdir: ${arena_folder:}/${method}/seed${seed}
  job:
    name: embedrl-rl
    chdir: false
  help:
    app_name: embedrl-rl
    header: |
      embedrl.rl: PPO on the paper's robots, beside CMA-ES (rl/ppo.py: torchrl's parts;
      rl=sb3: Stable-Baselines3's).  Results go to hydra.run.dir (metrics.csv with the
      evolution runs' columns, checkpoint.pt, learning_curve.png); the same command resumes.
    footer: |
      Examples:
        python -m embedrl.rl embedding=isomap sensors=72 dim=2 arena=one_obstacle
        python -m embedrl.rl embedding=identity sensors=6 rl.updates=300
        python -m embedrl.rl rl=sb3 embedding=identity sensors=6
        python -m embedrl.rl -m embedding=isomap,identity sensors=72,6
      Use --cfg job to see the composed config, --hydra-help for Hydra's own options.
    template: |
      ${hydra.help.header}
      == Configuration groups (group=option) ==
      $APP_CONFIG_GROUPS
      == Main keys (key=value) ==
      sensors    sonars the policy sees: a divisor of collect.sensors
      dim        embedding dimension (identity ignores it)
      runs       independent PPO runs, one after the other
      seed       run r: SeedSequence(seed) child r  device     cpu or cuda
      rl.updates, rl.envs, rl.lr, rl.reward (paper or progress), rl.eval_every, ...: conf/rl/default.yaml

      ${hydra.help.footer}
