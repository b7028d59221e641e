"""The folders are layers: a module imports (at the top or inside a function) only from its
own layer or those below it.  ``config`` and ``paths`` are the bottom (the user's errors,
one-value checks, composing); then sim and names (the names of conditions, a run folder's
name, and the paper's grid: a fault's legend is the simulator's); embedding and policy;
evolution; evaluate, envs, rl, bench, render and report (the drawings); app (the Hydra app)
and the package's ``__init__`` on top."""

import ast
from pathlib import Path

SRC = Path(__file__).parents[1] / "src" / "embedrl"
LAYERS = {"paths": 0, "config": 0, "cache": 0, "portable": 0, "kernel_cache": 0, "sim": 1,
          "names": 1, "embedding": 2, "policy": 2,
          "evolution": 3, "evaluate": 4, "envs": 4, "gym": 4, "rl": 4, "bench": 4, "render": 4,
          "report": 4, "app": 5, "__init__": 6, "__main__": 6}


def layer_of(module: str) -> int:
    return LAYERS[module.split(".")[1] if "." in module else "__init__"]


def imports(path: Path):
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            yield node.module
        elif isinstance(node, ast.Import):
            yield from (a.name for a in node.names)


def test_no_module_imports_from_a_layer_above_its_own():
    upward = []
    for path in sorted(SRC.rglob("*.py")):
        rel = path.relative_to(SRC.parent).with_suffix("")
        module = ".".join(rel.parts)
        own = layer_of(module if len(rel.parts) > 2 or rel.name != "__init__" else "embedrl")
        for target in imports(path):
            if target.startswith("embedrl.") and layer_of(target) > own:
                upward.append(f"{module} -> {target}")
    assert not upward, "\n".join(upward)


def test_config_sits_below_what_it_checks():
    assert {t for t in imports(SRC / "config.py") if t.startswith("embedrl")} <= {"embedrl.paths"}
