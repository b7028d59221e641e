# Isomap (scikit-learn), the paper's main embedding.
_target_: embedrl.embedding.isomap.Isomap
dim: ${dim}
n_neighbors: 10          # k of the k-NN graph (our choice; the paper does not say)
eigen_solver: auto       # auto | arpack | dense
path_method: auto        # auto | FW | D
method: exact             # exact | landmark (landmark Isomap: geodesics to `landmarks` readings only)
landmarks: 1000
projection: line         # line: the paper's translation | native: sklearn's transform
neighbors: exact         # exact | approx (faiss HNSW)
clip_alpha: false
