# An MLP autoencoder trained in torch (embedding/autoencoder.py): encoder D -> hidden -> dim,
# decoder mirrored, trained on the n_d chosen readings to reconstruct them.  Our choices
# throughout (the paper has no autoencoder).  About 5 s a fit of 3,000 readings on one CPU
# thread; cached like every fit, keyed by everything below.
_target_: embedrl.embedding.autoencoder.Autoencoder
dim: ${dim}
hidden: [64, 32]         # encoder widths, input side first; the decoder mirrors them
activation: tanh         # tanh | relu | elu
epochs: 300
lr: 0.003                # AdamW
batch_size: 128
weight_decay: 0.0
seed: 0                  # initial weights and batch order (the fit repeats bit for bit on CPU)
device: ${device}        # where it trains: the run's device (a CUDA fit is not promised bit for bit)
projection: line         # line: the paper's translation (fast loop) | native: the encoder itself
neighbors: exact         # exact | approx (faiss HNSW)
clip_alpha: false
