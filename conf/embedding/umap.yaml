# UMAP (McInnes et al.), through umap-learn (embedding/umap.py; pip install "embedrl[umap]").
# Seeded: with random_state set, umap-learn runs its layout on one thread (n_jobs is forced
# to 1), the price of a fit that repeats bit for bit.  About 10 s a fit of 3,000 readings
# on one core, plus numba's compilation (some 20 s, the first fit of a process).
_target_: embedrl.embedding.umap.UMAP
dim: ${dim}
n_neighbors: 15          # umap-learn's default
min_dist: 0.1            # umap-learn's default
metric: euclidean
n_epochs: null           # null: umap-learn's choice (500 below 10,000 readings)
random_state: 0
projection: line         # line: the paper's translation | native: umap-learn's transform
neighbors: exact         # exact | approx (faiss HNSW)
clip_alpha: false
