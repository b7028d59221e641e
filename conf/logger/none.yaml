# No logger: metrics.csv only.  Others: logger=csv | tensorboard | mlflow | wandb (torchrl's).
kind: none
