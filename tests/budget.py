"""How many generated cases the suite runs: ``EMBEDRL_EXAMPLES`` (default 20) scales every
generated count alike, hypothesis's examples and the seeded bad inputs and kills, so that
``EMBEDRL_EXAMPLES=40 make test`` runs twice the cases of each (the counts it prints at the
end double with it)."""

import os

EXAMPLES = int(os.environ.get("EMBEDRL_EXAMPLES", 20))
DEFAULT = 20


def scaled(n: int) -> int:
    """``n`` cases at the default budget, scaled by ``EMBEDRL_EXAMPLES / 20`` (at least 1)."""
    return max(1, round(n * EXAMPLES / DEFAULT))
