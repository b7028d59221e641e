# nevergrad's OnePlusOne: a (1+1)-ES with the one-fifth rule, asked popsize genomes at once
# (num_workers = popsize).  Its array starts at x0 with mutation sigma0.
kind: oneplusone
x0: 0.5
sigma0: 0.25
popsize: null        # null: pycma's default 4 + floor(3 ln n)
budget: null         # OnePlusOne does not use it
