# @package _global_
# Issue 10, question 1 (the paper's section VII): does Isomap over many redundant sonars
# match evolved placement of 3 to 6 sonars at equal evaluations?
#   python -m embedrl +experiment=allocation hydra/launcher=joblib
# Each condition is one file of conf/condition/ (policy, embedding, sensors, dim).
runs: 20
max_evals: 1000
sweep_name: allocation
hydra:
  mode: MULTIRUN
  sweeper:
    params:
      arena: one_obstacle,two_obstacles
      +condition: alloc3,alloc4,alloc6,ibp3,ibp4,ibp6,isomap72_2,isomap24_2
