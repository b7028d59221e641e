# @package _global_
# KernelPCA.72.2: 72 redundant sonars reduced to 2 dims by Kernel PCA.
defaults:
  - override /embedding: kpca
sensors: 72
dim: 2
