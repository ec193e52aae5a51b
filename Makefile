# Two commands on a fresh machine with Python 3.11: `make demo` and `make test`.
PYTHON ?= python3.11
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed

.PHONY: demo test test-slow bench lint clean clean-cache

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	$(BIN)/pip install --quiet -e '.[dev]'
	touch $(STAMP)

demo: $(STAMP)
	$(BIN)/highalpha demo

test: $(STAMP)
	$(BIN)/python -m pytest -q -m "not slow"

# Long checks (NESC F-16 cases, JSBSim peer, large runs): a separate job.
test-slow: $(STAMP)
	$(BIN)/pip install --quiet -e '.[dev,bench]'
	$(BIN)/python -m pytest -q -m "slow or peer"

bench: $(STAMP)
	$(BIN)/pip install --quiet -e '.[bench]'
	for b in benchmarks/bench_*.py benchmarks/peer_*.py benchmarks/report_*.py; do \
		[ -f "$$b" ] || continue; echo "== $$b"; $(BIN)/python $$b || exit 1; done

lint: $(STAMP)
	$(BIN)/ruff check src tests benchmarks

# numba checks a cached kernel against its own file only: after updating a checkout in place,
# a kernel that inlines functions of other files may load stale. This drops every cached kernel.
clean-cache:
	find src benchmarks -name '*.nbi' -delete -o -name '*.nbc' -delete

clean:
	rm -rf $(VENV) build *.egg-info src/*.egg-info
