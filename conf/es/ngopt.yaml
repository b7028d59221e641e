# nevergrad's NGOpt: it picks an algorithm from the dimension, the budget and num_workers
# (= popsize).  Its array starts at x0 with mutation sigma0.
kind: ngopt
x0: 0.5
sigma0: 0.25
popsize: null        # null: pycma's default 4 + floor(3 ln n)
budget: 1000         # what NGOpt chooses by (fixed: a run continued past it keeps its choice)
