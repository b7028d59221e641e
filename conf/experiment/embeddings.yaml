# @package _global_
# Which embedding? Every one the project has, on the paper's task: from 72 and from 24
# sonars to 2 dimensions, in both obstacle arenas, 20 runs of 250 evaluations each.
#   python -m embedrl +experiment=embeddings hydra/launcher=joblib hydra.launcher.n_jobs=2
# Isomap and Kernel PCA are not run again: their jobs are the paper grid's (results/paper,
# cut at 250 evaluations by the report):
#   python -m embedrl.report.embeddings results/embeddings results/paper --out docs/embeddings
# umap needs the extra: pip install "embedrl[umap]".
runs: 20
max_evals: 250
dim: 2
sweep_name: embeddings
hydra:
  mode: MULTIRUN
  sweep:
    dir: results/embeddings       # committed, as results/paper (results/README.md)
  sweeper:
    params:
      arena: one_obstacle,two_obstacles
      embedding: pca,lle,laplacian,umap,autoencoder
      sensors: 72,24
