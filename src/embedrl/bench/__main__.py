"""``python -m embedrl.bench {sim,embed,evolve,laps,optimizers} [options]``."""

import importlib
import sys

BENCHES = {"sim": "embedrl.bench.sim", "embed": "embedrl.bench.embed",
           "evolve": "embedrl.bench.evolve", "laps": "embedrl.bench.laps",
           "optimizers": "embedrl.bench.optimizers"}


def main(argv=None):
    argv = sys.argv[1:] if argv is None else argv
    if not argv or argv[0] not in BENCHES:
        print(f"usage: python -m embedrl.bench {{{','.join(BENCHES)}}} [options]",
              file=sys.stderr)
        return 2
    importlib.import_module(BENCHES[argv[0]]).main(argv[1:])
    return 0


if __name__ == "__main__":
    sys.exit(main())
