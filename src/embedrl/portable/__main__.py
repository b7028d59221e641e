"""``python -m embedrl.portable [--env] [portable=true|false]``: the mode a command line
gives, its pins and the code path each library took (``--env``: the pins as shell lines)."""

import json
import sys

from embedrl.portable import configure, environment_lines, machine


def main(argv: list[str]) -> int:
    if "--help" in argv or "-h" in argv:
        print("usage: python -m embedrl.portable [--env] [portable=true|false]\n"
              "  the mode this command line gives, the pins and what each library loaded;\n"
              "  --env: the pins as export lines for a shell")
        return 0
    if "--env" in argv:
        print("\n".join(environment_lines()))
        return 0
    # lazy: portable mode pins the libraries' dispatch before any of them loads
    import numpy  # noqa: F401  (loaded, so that its code path is reported)
    import torch  # noqa: F401
    from numba.core import config  # noqa: F401
    print(json.dumps(machine(), indent=2))
    return 0


if __name__ == "__main__":
    configure(sys.argv[1:])
    sys.exit(main(sys.argv[1:]))
