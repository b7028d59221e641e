# Each sonar dead (reads 1.5 m, no echo) for the whole episode with probability p,
# or exactly k of them chosen at random (faults.k=3; then p is not used).
kind: dead
p: 0.05
k: null
sigma: 0.0
