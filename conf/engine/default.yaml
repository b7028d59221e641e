# The loop that runs each generation's episodes (evolution/evaluate.py).
#   auto:      fast where it applies (CPU; identity or the line projection with exact
#              neighbours), else reference
#   fast:      the compiled loop with the exact incremental neighbour search (evolution/numba_backend/episodes.py)
#   reference: sim.run_episodes with torch calls (any embedding, any device)
kind: auto
cached: 64           # fast loop: training readings kept per robot between full scans (K)
# fast loop: a robot back at a pose it held a whole number of steps ago, at one action all the
# way round, is moved to its episode's end without sensing (evolution/numba_backend/laps.py): the same
# episode, bit for bit, wherever the action would indeed have held.  off: every step sensed
# (the loop before lap skipping, bit for bit).
laps: skip           # skip | off
lap_fire_margin: 0.01  # m: every sensing step of such a lap sees an obstacle this far inside range
