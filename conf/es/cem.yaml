# The cross-entropy method (EvoTorch's functional API): each generation the search
# distribution (a separable Gaussian) is refitted to the best part of the population.
kind: cem
x0: 0.5
sigma0: 0.25                 # the first standard deviation of every gene
popsize: null                # null: pycma's default 4 + floor(3 ln n)
parenthood_ratio: 0.5        # the share of the population the next distribution is fitted to
stdev_max_change: 0.2        # a standard deviation moves <= 20 % a generation (null: free)
