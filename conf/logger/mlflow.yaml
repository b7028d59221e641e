# torchrl's MLFlowLogger; tracking_uri null: a file store in <run folder>/mlruns.
kind: mlflow
tracking_uri: null
