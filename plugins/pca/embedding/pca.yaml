_target_: pca_embedding.PCAEmbedding
dim: ${dim}
whiten: false
