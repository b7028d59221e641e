"""The tutorials (docs/tutorials/*.py, jupytext's percent format) run top to bottom, as a
reader runs them, at the budgets their first cell sets: an error in any cell fails here,
naming the tutorial and the cell. Each new tutorial is run for free."""

import os
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
TUTORIALS = sorted((ROOT / "docs" / "tutorials").glob("*.py"))
jupytext = pytest.importorskip("jupytext")
nbclient = pytest.importorskip("nbclient")


def test_there_are_the_three_tutorials_the_site_lists():
    names = [p.stem for p in TUTORIALS]
    assert names == ["first_robot", "sweep_and_report", "your_own_embedding"]
    nav = (ROOT / "mkdocs.yml").read_text().split("\nnav:", 1)[1]
    assert nav.index("tutorials/first_robot.py") < nav.index("API reference")
    for name in names:
        assert f"tutorials/{name}.py" in nav


def failed_cell(nb, error) -> str:
    """'cell N (its first line): the error's last line', for the cell that raised."""
    for index, cell in enumerate(nb.cells):
        for output in cell.get("outputs", []):
            if output.get("output_type") == "error":
                first = cell.source.strip().splitlines()[0] if cell.source.strip() else ""
                return f"cell {index} ({first[:70]}): {output['ename']}: {output['evalue']}"
    return str(error).strip().splitlines()[-1]


def run_notebook(path: Path, cwd: Path, timeout: int = 300):
    """Execute ``path`` in a fresh kernel of this Python, in ``cwd``; returns the notebook."""
    nb = jupytext.read(path)
    client = nbclient.NotebookClient(nb, timeout=timeout, kernel_name="python3",
                                     resources={"metadata": {"path": str(cwd)}})
    try:
        client.execute()
    except nbclient.exceptions.CellExecutionError as error:
        pytest.fail(f"{path.name}: {failed_cell(nb, error)}", pytrace=False)
    return nb


@pytest.fixture(autouse=True)
def _this_python(monkeypatch, tmp_path):
    # the kernel is this Python's own (a user's kernelspec named python3 elsewhere is not
    # looked up first), and the figures are drawn by the kernel's inline backend
    monkeypatch.setenv("JUPYTER_PREFER_ENV_PATH", "1")
    monkeypatch.setenv("JUPYTER_DATA_DIR", str(tmp_path / "jupyter"))
    monkeypatch.setenv("MPLBACKEND", "module://matplotlib_inline.backend_inline")
    monkeypatch.delenv("EMBEDRL_PLUGIN_PATH", raising=False)
    monkeypatch.setenv("PATH", f"{Path(sys.executable).parent}{os.pathsep}"
                               f"{os.environ.get('PATH', '')}")


@pytest.mark.parametrize("path", TUTORIALS, ids=[p.stem for p in TUTORIALS])
def test_the_tutorial_runs_top_to_bottom_with_its_figures(path, tmp_path, monkeypatch):
    cwd, temporary = tmp_path / "cwd", tmp_path / "tmp"
    cwd.mkdir()
    temporary.mkdir()
    monkeypatch.setenv("TMPDIR", str(temporary))     # its WORK = None folder, removed after
    nb = run_notebook(path, cwd)
    code = [c for c in nb.cells if c.cell_type == "code"]
    assert all(c.get("execution_count") for c in code), "a code cell did not run"
    figures = sum("image/png" in o.get("data", {}) for c in code for o in c.outputs)
    assert figures >= 2, f"{path.name}: {figures} figures shown"
    assert not list(cwd.iterdir()), "a tutorial wrote into the folder it was started in"
    assert list(temporary.iterdir()), "a tutorial kept its runs elsewhere than in WORK"


def test_an_error_in_a_cell_fails_naming_the_cell(tmp_path):
    bad = tmp_path / "bad.py"
    bad.write_text("# %% [markdown]\n# # A broken tutorial\n\n# %%\nx = 1\n\n"
                   "# %%\nfrom embedrl.sim import Arena\nArena.load('no_such_arena')\n")
    with pytest.raises(pytest.fail.Exception) as failed:
        run_notebook(bad, tmp_path)
    message = str(failed.value)
    assert message.startswith("bad.py: cell 2 (from embedrl.sim import Arena): ")
    assert "no_such_arena" in message
