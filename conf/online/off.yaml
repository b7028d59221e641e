# The embedding is fitted once, before evolution (the paper).  `every` and `fresh` are
# used by online=align and online=raw only (kept here so that a sweep over online can set
# them once for all its jobs).
mode: "off"
every: 5
fresh: 300
