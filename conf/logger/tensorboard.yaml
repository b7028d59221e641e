# torchrl's TensorboardLogger: event files under <run folder>/logs/ (tensorboard --logdir ...).
kind: tensorboard
dir: logs
