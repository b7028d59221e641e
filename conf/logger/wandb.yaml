# torchrl's WandbLogger; offline by default (wandb sync <run folder>/wandb/... to upload).
kind: wandb
offline: true
project: embedrl
