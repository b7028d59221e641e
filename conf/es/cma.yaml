# CMA-ES (pycma) on the flat genome, full covariance (the paper's); it minimises -fitness.
kind: cma
x0: 0.5              # our choice: every gene starts at 0.5
sigma0: 0.25         # our choice
popsize: null        # null: pycma's default 4 + floor(3 ln n)
