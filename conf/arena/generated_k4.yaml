# A distribution of generated worlds: every generation's episodes run in 4 worlds drawn
# afresh for it (the same for every run and genome), fitness summed over worlds and starts.
#   python -m embedrl arena=generated_k4
defaults:
  - generated
per_generation: 4
