# Two commands do everything on a fresh machine: `make demo` and `make test` (`make docs`: the site).
PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
DOCS_STAMP := $(VENV)/.installed-docs
EXTRAS ?= test,sim,dask,export
DOCS_OUT := out/docs

.PHONY: demo profile-demo test test-full bench docs clean install

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PY) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e ".[$(EXTRAS)]"
	touch $(STAMP)

$(DOCS_STAMP): $(STAMP)
	$(BIN)/python -m pip install --quiet -e ".[$(EXTRAS),docs]"
	touch $(DOCS_STAMP)

install: $(STAMP)

demo: $(STAMP)
	$(BIN)/bipedlab reproduce --out out

# The demo with each report section's seconds, their sum and the wall time (on stderr).
profile-demo: $(STAMP)
	$(BIN)/bipedlab reproduce --out out --timings

# Lint first (ruff: the configuration is in pyproject.toml), then the whole suite.
test: $(STAMP)
	$(BIN)/ruff check bipedlab tests benchmarks examples docs/conf.py
	$(BIN)/python -m pytest -q

test-full: $(STAMP)
	BIPEDLAB_FULL=1 $(BIN)/python -m pytest -q

bench: $(STAMP)
	$(BIN)/python benchmarks/bench_passive.py
	$(BIN)/python benchmarks/bench_lipm.py

# The site, warnings as errors. The generated API pages and the environment are made afresh each time
# (-E), so a page of a removed name cannot linger and a warning cannot hide in a cached page.
docs: $(DOCS_STAMP)
	rm -rf docs/api/generated $(DOCS_OUT)
	$(BIN)/sphinx-build -E -W --keep-going -q -b html docs $(DOCS_OUT)
	@echo "documentation: $(DOCS_OUT)/index.html"

clean:
	rm -rf $(VENV) out .pytest_cache docs/api/generated
