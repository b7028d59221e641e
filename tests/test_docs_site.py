"""The API reference site (mkdocs.yml): it builds with --strict (a broken link fails, to a page
or to a repository file: docs/hooks.py), it has a page for each public object, and every
object it documents, and every public method of theirs, has a docstring."""

import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
pytest.importorskip("mkdocstrings")

# the objects the site must document (issue: the public API), and the page of each
PUBLIC = {
    "embeddings": ["embedrl.embedding.base.Embedding", "embedrl.embedding.check.check_embedding",
                   "embedrl.embedding.registry.make_embedding"],
    "simulator": ["embedrl.sim.arena.Arena", "embedrl.sim.sonar.cast_sonar",
                  "embedrl.sim.env.SonarEnv", "embedrl.envs.EmbedReadings"],
    "evolution": ["embedrl.evolution.loop.evolve", "embedrl.evolution.optimizers.Optimizer"],
    "report": ["embedrl.report.__main__.main", "embedrl.report.stats"],
}


def documented() -> list[str]:
    """Every ``::: identifier`` of docs/api/."""
    found = []
    for page in sorted((ROOT / "docs" / "api").glob("*.md")):
        found += re.findall(r"^::: (\S+)", page.read_text(), flags=re.M)
    return found


def test_the_site_builds_strict_with_a_page_for_each_public_object(tmp_path):
    r = subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict", "--site-dir",
                        str(tmp_path / "site")], cwd=ROOT, capture_output=True, text=True,
                       timeout=300, env={"NO_MKDOCS_2_WARNING": "1", "PATH": "/usr/bin:/bin",
                                         # the tutorials as pages, not run (test_tutorials
                                         # runs them)
                                         "EMBEDRL_DOCS_EXECUTE": "false"})
    assert r.returncode == 0, r.stderr[-3000:]
    for page, objects in PUBLIC.items():
        html = (tmp_path / "site" / "api" / page / "index.html").read_text()
        for name in objects:
            assert f'id="{name}"' in html, f"{name} is not on api/{page}"
    assert (tmp_path / "site" / "paper" / "report" / "index.html").is_file()
    for name in ("first_robot", "your_own_embedding", "sweep_and_report"):
        html = (tmp_path / "site" / "tutorials" / name / "index.html").read_text()
        assert "jp-Notebook" in html or "jupyter-wrapper" in html, f"{name} is not a notebook"
        # a tutorial's links to pages (../run_folders.md) point at them in the site
        assert not re.search(r'href="[^":]+\.(md|py)"', html), f"{name}: a link not rewritten"


def test_every_documented_object_and_its_public_methods_have_docstrings():
    import griffe
    package = griffe.load("embedrl", search_paths=[str(ROOT / "src")],
                          docstring_parser="numpy", allow_inspection=False)
    missing = []
    for name in documented():
        obj = package[name.removeprefix("embedrl.")]
        if not (obj.docstring and obj.docstring.value.strip()):
            missing.append(name)
        if obj.is_class:
            for member in obj.members.values():
                if member.is_alias or member.name.startswith("_"):
                    continue
                if (member.is_function or member.is_class) and not (
                        member.docstring and member.docstring.value.strip()):
                    missing.append(f"{name}.{member.name}")
    assert not missing, f"no docstring: {', '.join(missing)}"
    assert all(name in documented() for names in PUBLIC.values() for name in names)
