# Every reading gets Gaussian noise of sigma metres, clipped to [0, 1.5].
kind: noise
p: 0.0
k: null
sigma: 0.05
