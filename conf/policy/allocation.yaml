# Evolved sensor allocation (issue 10, the paper's section VII): the genome carries k sensor
# directions, then an IBP over those k raw readings (no embedding; `sensors` and the
# embedding group are not used).  Gene i puts sensor i at 2 pi (i / k + g_i - 0.5) from the
# heading: equiangular at CMA-ES's start x0 = 0.5.  Legend: Alloc.k.
kind: allocation
k: 4               # sensors whose directions evolve: 1 to 72
n_instances: 5
