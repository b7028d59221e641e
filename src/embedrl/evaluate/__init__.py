"""Finished runs' best genomes evaluated again, under sonar faults (``python -m
embedrl.evaluate``)."""
