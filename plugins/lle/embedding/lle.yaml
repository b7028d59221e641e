_target_: lle_embedding.LLEEmbedding
dim: ${dim}
n_neighbors: 12
method: standard     # standard | modified | hessian | ltsa
reg: 0.001
