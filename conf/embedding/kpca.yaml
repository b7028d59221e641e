# Kernel PCA (scikit-learn).
_target_: embedrl.embedding.kpca.KernelPCA
dim: ${dim}
kernel: rbf              # our choice; the paper does not say
gamma: null              # null: 1 / n_features
degree: 3
eigen_solver: auto       # auto | dense | arpack | randomized
random_state: 0
method: exact             # exact | nystroem (PCA of Nystroem features from `landmarks` readings)
landmarks: 1000
projection: line
neighbors: exact
clip_alpha: false
