# PPO (python -m embedrl.rl): torchrl's collector, GAE and ClipPPOLoss (rl/ppo.py).
library: torchrl       # torchrl (rl/ppo.py) | sb3: Stable-Baselines3's PPO (rl=sb3, rl/sb3.py)
name: PPO              # the methods' prefix: PPO.Isomap.72.2
updates: 150           # PPO updates (each on one collected batch)
frames_per_batch: 2048 # robot-steps a batch (envs robots x 2048 / envs steps)
envs: 32               # robots collecting at once; robot b starts at arena start b % 5
epochs: 4              # passes over a batch
minibatch: 256
lr: 3.0e-4
gamma: 0.995
lmbda: 0.95
clip: 0.2
entropy: 1.0e-3
max_grad_norm: 1.0
hidden: 64             # units of each of the actor's and critic's two layers
reward: progress       # paper: the episode's evaluation at its end | progress: plus a dense term
progress: 0.1          # reward=progress: per metre gained towards the goal line
max_steps: 1000        # training episodes' time-out (the measurement keeps sim.max_steps)
eval_every: 25         # updates between measurements of the deterministic policy: each costs
                       # up to 5 x sim.max_steps robot-steps on the reference loop (a policy
                       # that circles runs to the time-out), as much as 25 updates of training
