# The sonars chosen as for dead (probability p, or exactly k) each read one value, drawn
# uniformly in [0, 1.5] m, for the whole episode.
kind: stuck
p: 0.05
k: null
sigma: 0.0
