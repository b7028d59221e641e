# Each reading, each step, is lost (reads 1.5 m) with probability p.
kind: dropout
p: 0.05
k: null
sigma: 0.0
