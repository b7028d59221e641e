# sep-CMA-ES: pycma with a diagonal covariance (CMA_diagonal), O(n) per update.
kind: sep_cma
x0: 0.5              # as es=cma
sigma0: 0.25         # as es=cma
popsize: null        # null: pycma's default 4 + floor(3 ln n)
