"""``python -m embedrl.bench {sim,embed,evolve,laps,optimizers,scale,startup,compose}
[options]``."""

import importlib
import sys

from embedrl.config import UserError

BENCHES = {"sim": "embedrl.bench.sim", "embed": "embedrl.bench.embed",
           "evolve": "embedrl.bench.evolve", "laps": "embedrl.bench.laps",
           "optimizers": "embedrl.bench.optimizers", "scale": "embedrl.bench.scale",
           "startup": "embedrl.bench.startup", "compose": "embedrl.bench.compose"}


def main(argv=None):
    argv = sys.argv[1:] if argv is None else argv
    if not argv or argv[0] not in BENCHES:
        print(f"usage: python -m embedrl.bench {{{','.join(BENCHES)}}} [options]",
              file=sys.stderr)
        return 2
    try:
        importlib.import_module(BENCHES[argv[0]]).main(argv[1:])
    except UserError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
