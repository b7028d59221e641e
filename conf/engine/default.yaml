# The loop that runs each generation's episodes (evolution/evaluate.py).
#   auto:      fast where it applies (CPU; identity or the line projection with exact
#              neighbours), else reference
#   fast:      the compiled loop with the exact incremental neighbour search (evolution/fast.py)
#   reference: sim.run_episodes with torch calls (any embedding, any device)
kind: auto
cached: 64           # fast loop: training readings kept per robot between full scans (K)
