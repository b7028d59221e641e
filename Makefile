# Two commands do everything on a fresh machine:  make run   and   make test
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed
# torch first and exactly as pinned: an open range would pull a multi-GB CUDA build.
TORCH  := $(shell grep -E '^torch==' constraints.txt)

.PHONY: run test bench docs lint setup clean

setup: $(STAMP)

$(STAMP): pyproject.toml constraints.txt
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q --disable-pip-version-check -c constraints.txt "$(TORCH)"
	$(PY) -m pip install -q --disable-pip-version-check -c constraints.txt -e ".[dev,bench,ann,gym,sb3,docs,umap,optimizers,cluster,tune,loggers]"
	# umap-learn's numba kernels compile once per environment (about 2 min of one core) and
	# are cached beside it: here, with the install, not in the first run or test that fits UMAP
	NUMBA_NUM_THREADS=1 $(PY) -c "from embedrl.embedding.umap import warm_up; warm_up()"
	# and the fast loop's (some 35 s of one core; beside the sources, recompiled after an edit)
	NUMBA_NUM_THREADS=1 $(PY) -m embedrl.evolution.warm
	touch $(STAMP)

run: $(STAMP)
	$(PY) -m embedrl

# three workers of one thread each (tests/conftest.py): with two, a third of the two cores
# sat idle while tests waited on the processes they start; files in conftest.py's order
# (the longest first), not xdist's (those of most tests first, which left the soak last);
# bytecode cached even where the environment says not to (PYTHONDONTWRITEBYTECODE): the
# suite starts some 200 Python processes, and each compiled embedrl's sources anew (0.3 s)
test: $(STAMP)
	$(PY) -m ruff check src tests plugins docs/tutorials
	env -u PYTHONDONTWRITEBYTECODE $(PY) -m pytest -n 3 --dist loadfile --no-loadscope-reorder

bench: $(STAMP)
	$(PY) -m embedrl.bench sim

# the API reference site into site/ (mkdocs.yml; offline: nothing fetched), the tutorials run
# by the build (a few minutes) in the kernel of this environment
docs: $(STAMP)
	NO_MKDOCS_2_WARNING=1 JUPYTER_PREFER_ENV_PATH=1 $(PY) -m mkdocs build --strict

lint: $(STAMP)
	$(PY) -m ruff check src tests plugins docs/tutorials

clean:
	rm -rf $(VENV) .cache outputs multirun site
