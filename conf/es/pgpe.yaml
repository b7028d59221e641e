# PGPE with the ClipUp optimizer (EvoTorch's functional API), symmetric sampling,
# centred ranking.  The first distribution is pycma's: mean x0, standard deviation sigma0.
kind: pgpe
x0: 0.5
sigma0: 0.25                 # the first standard deviation of every gene
popsize: null                # null: pycma's default 4 + floor(3 ln n), made even (pairs)
center_learning_rate: null   # null: max_speed / 2 (ClipUp's rule of thumb)
max_speed: null              # null: sigma0 * sqrt(n) / 15, the first radius / 15
stdev_learning_rate: 0.1     # EvoTorch's examples
stdev_max_change: 0.2        # EvoTorch's default: a standard deviation moves <= 20 % a step
