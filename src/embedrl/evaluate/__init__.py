"""Finished runs evaluated again: under sonar faults (``python -m embedrl.evaluate``), and
for the robot-steps they spent (``python -m embedrl.evaluate.steps``)."""

from __future__ import annotations

from pathlib import Path

from embedrl.config import UserError


def parse_folder_options(argv: list[str], keys: set[str], usage: str
                         ) -> tuple[Path, dict[str, str]]:
    """``FOLDER key=value ...`` -> (folder, options); a one-line error for anything else."""
    if not argv or "=" in argv[0]:
        raise UserError(f"usage: {usage}")
    options = {}
    for arg in argv[1:]:
        key, sep, value = arg.partition("=")
        if not sep or key not in keys:
            raise UserError(f"{arg}: expected key=value with key one of {', '.join(sorted(keys))}")
        options[key] = value
    return Path(argv[0]), options
