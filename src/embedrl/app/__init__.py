"""The Hydra app: ``python -m embedrl``."""
