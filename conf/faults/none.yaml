# No sonar faults: the paper.  Other kinds: faults=dead | stuck | noise | dropout (sim/faults.py).
kind: none
p: 0.0
k: null
sigma: 0.0
