# @package _global_
# Do policies learned over an embedding work in worlds they never saw, and does training on
# many worlds help?  Six conditions trained in two_obstacles and on a distribution of
# generated worlds (4 a generation), Isomap.72.2 on the distribution also with online=align
# (13 jobs), then all evaluated in the same 100 held-out worlds:
#   python -m embedrl +experiment=generalization hydra/launcher=joblib
#   python -m embedrl.evaluate results/generalization worlds=generated worlds.count=100
runs: 20
max_evals: 500
sweep_name: generalization
hydra:
  mode: MULTIRUN
  sweep:
    dir: results/generalization   # committed, as results/paper (results/README.md)
  sweeper:
    params:
      arena: generated_k4,two_obstacles
      +condition: isomap72_2,isomap24_2,kpca72_2,ibp72,ibp24,ibp6,isomap72_2_align
