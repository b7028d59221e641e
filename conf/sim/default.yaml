# The robot and the episode (SPEC; paper V-A). Units: metres, seconds, radians.
radius: 0.3          # robot body
max_range: 1.5       # sonar range from the body surface
dt: 0.05             # 20 steps per second
speed_free: 0.5      # m/s when no sensor fires
speed_sensing: 0.2   # m/s when some sensor fires (turn rate (a - 0.5) * pi/2)
max_steps: 10000     # 500 s per examination
