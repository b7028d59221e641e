# Stage 1 of the paper: a 72-sonar robot (collect.sensors) wanders in the collection arena; readings where
# no sensor fires are dropped; n_d of the rest are sampled at random (seeded).
arena: collect       # a name from conf/arena/ or a path to a YAML file
robots: 64           # wanderers simulated at once
pool: 30000          # firing readings gathered before sampling
n_d: 3000            # readings kept (the paper's n_d)
hold_min: 0.5        # s: each random action is held for a random time in [hold_min, hold_max]
hold_max: 2.0
seed: 0
sensors: 72          # the collection robot's sonars; the policy's `sensors` must divide it
