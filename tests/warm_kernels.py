"""Compile the fast loop's kernels into numba's on-disk cache, once, before the test workers
start (conftest.py runs this under ``make test``'s xdist, beside the workers' start): a
checkout whose kernel sources changed since ``make setup`` compiled them would otherwise
compile them in each worker, and in each process a test starts before the cache is written
(some 20 s of CPU each).  The variants are ``embedrl.evolution.warm``'s: every one the
suite runs."""

from embedrl.evolution.warm import warm_up

warm_up()
