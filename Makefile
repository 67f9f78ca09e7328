# Two commands do everything on a fresh machine: `make demo` and `make test`.
PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
EXTRAS ?= test,sim,dask,export

.PHONY: demo test test-full bench clean install

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PY) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e ".[$(EXTRAS)]"
	touch $(STAMP)

install: $(STAMP)

demo: $(STAMP)
	$(BIN)/bipedlab reproduce --out out

test: $(STAMP)
	$(BIN)/python -m pytest -q

test-full: $(STAMP)
	BIPEDLAB_FULL=1 $(BIN)/python -m pytest -q

bench: $(STAMP)
	$(BIN)/python benchmarks/bench_passive.py
	$(BIN)/python benchmarks/bench_lipm.py

clean:
	rm -rf $(VENV) out .pytest_cache
