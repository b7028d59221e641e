"""``python -m embedrl [overrides]``: see ``python -m embedrl --help``."""

import sys

from embedrl.app.main import cli

if __name__ == "__main__":
    sys.exit(cli())
