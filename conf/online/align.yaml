# Online embedding with the paper's "isomorphism mechanism" (section VII; issue 10): every
# `every` generations each run's training readings take `fresh` readings its last
# generation's robots saw (the oldest go; the set stays n_d), the embedding is refitted,
# and the new images are mapped onto the old ones by a similarity transform fitted on the
# readings both sets share (embedding/align.py).  Legend: <method>+align.
mode: align
every: 5          # generations between refits
fresh: 300        # readings replaced at each refit
