# The two commands of the README's quick start: `make demo` and `make test`.
# Each builds its own virtual environment in .venv (once) and installs the project into it.
PYTHON ?= python3
VENV ?= .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: demo test lint bench clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e ".[dev]"
	@# the kernels ahead of time: commands then start without numba (about a minute, once);
	@# without a C compiler they run just in time, with the same results, starting slower
	$(BIN)/rgbd-rbf compile -q || echo "kernels not compiled ahead of time (no C compiler?): commands start slower" >&2
	touch $(STAMP)

demo: $(STAMP)
	$(BIN)/rgbd-rbf demo --output demo-output

test: $(STAMP)
	$(BIN)/python -m pytest -q

lint: $(STAMP)
	$(BIN)/ruff check src tests benchmarks examples fuzz
	$(BIN)/ruff format --check src tests benchmarks examples fuzz
	$(BIN)/mypy

bench: $(STAMP)
	$(BIN)/python benchmarks/run.py

clean:
	rm -rf $(VENV) demo-output .pytest_cache .ruff_cache .mypy_cache
