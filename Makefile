# Quick start:  make demo   (runs `softbot demo`)   |   make test   (lint, type-check, import layers, tests, numeric tests again under another arithmetic)
PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: demo test test-long lint typecheck imports docs bench clean

$(STAMP): pyproject.toml
	$(PY) -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade pip
	$(BIN)/python -m pip install -q -e ".[dev]"
	touch $(STAMP)

demo: $(STAMP)
	$(BIN)/softbot demo --out report

lint: $(STAMP)
	$(BIN)/ruff check src tests benchmarks

typecheck: $(STAMP)
	$(BIN)/mypy

# the layers contract and the no-cycles contract in pyproject.toml ([tool.importlinter])
imports: $(STAMP)
	$(BIN)/lint-imports --no-cache

# The numeric tests run a second time under another arithmetic (another BLAS kernel, XLA instruction set
# and XLA's CPU code emitters: its default fusion emitters, which configure() replaces where it can), so a
# test that pins digits this machine happens to give fails here, not on a user's machine.
# --dist loadgroup: a module's tests share one worker, so what they compile is compiled once, not on both;
# the modules that share one expensive session fixture form one group (tests/conftest.py, SHARED_GROUPS).
OTHER_ARITHMETIC := OPENBLAS_CORETYPE=Prescott XLA_FLAGS="--xla_cpu_max_isa=AVX --xla_cpu_use_fusion_emitters=true"
# --max-worker-restart 2: a test that kills its worker every time is not tried on for ever (tests/worker_crashes.py)
PYTEST := $(BIN)/python -m pytest -n 2 --dist loadgroup --max-worker-restart 2

test: lint typecheck imports
	$(MKDOCS) build --strict --quiet
	$(PYTEST) tests
	$(OTHER_ARITHMETIC) $(PYTEST) -m numeric tests

# The paper pages' long commands (walks, sweeps, designs, the demo: docs/hooks/not_run.toml, checked = "dry"),
# computed in full as written, and the bristle page's benchmark (checked = "benchmark"): about 26 min on 2
# cores, so `make test` only parses, reads and validates the commands. CI runs this after `make test` (.ci/run).
test-long: $(STAMP)
	SOFTBOT_LONG_DOCS=1 $(PYTEST) tests/test_docs_long.py -k "computes_and_answers or benchmark_command"

# The documentation site (mkdocs.yml) into site/: open site/index.html, or serve it with live reload by
# `.venv/bin/mkdocs serve` (http://127.0.0.1:8000). --strict: a broken link or reference stops the build.
MKDOCS := NO_MKDOCS_2_WARNING=1 $(BIN)/mkdocs
docs: $(STAMP)
	$(MKDOCS) build --strict --quiet
	@echo "the site is in site/: open site/index.html (or run: $(BIN)/mkdocs serve)"

bench: $(STAMP)
	$(BIN)/python benchmarks/run.py

clean:
	rm -rf $(VENV) report site
