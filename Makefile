# The project's commands; CI runs `make test` exactly as a person would.
PYTHON ?= python3
# torch comes first, pinned, so no resolver can pull a CUDA build.
setup:
	$(PYTHON) -m pip install -q torch==2.13.0
	$(PYTHON) -m pip install -q -e '.[test]'

demo: setup
	privreal demo

test: setup lint
	$(PYTHON) -m pytest

lint:
	$(PYTHON) -m ruff check privreal cli tests benchmarks scripts
	$(PYTHON) -m ruff format --check privreal cli tests benchmarks scripts

bench:
	$(PYTHON) benchmarks/sim_throughput.py
	$(PYTHON) benchmarks/pipeline.py
	$(PYTHON) benchmarks/runner_loop.py

.PHONY: setup demo test lint bench
