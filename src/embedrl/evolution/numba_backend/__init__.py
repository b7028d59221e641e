"""The fast loop: a population's episodes compiled by numba, one robot at a time.

It mirrors the reference, ``evolution/evaluate.py`` over ``sim/world.py``'s batched
``run_episodes``, and is tested against it (``tests/test_fast.py``: where an episode on a
decision edge ends apart, and how often).  ``episodes.py`` is the entry
(``run_episodes_fast``, ``supports``); ``kernels.py`` a step (move, sense, act) over
``robot.py`` (one robot's motion and sonar), ``laps.py`` (lap skipping), ``search.py`` and
``incremental.py`` (the exact nearest two that remembers each robot's last scan) and
``faults.py`` (the sonar faults' draws).
"""
