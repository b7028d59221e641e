_target_: laplacian_embedding.LaplacianEigenmaps
dim: ${dim}
n_neighbors: 12
