# Two commands do everything on a fresh machine: `make demo` and `make test` (`make docs`: the site).
PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
DEMO_STAMP := $(VENV)/.installed-demo
DOCS_STAMP := $(VENV)/.installed-docs
EXTRAS ?= test,sim,tune,dask,export
# what the report needs: the demo installs no more (the other extras come with `make test`)
DEMO_EXTRAS ?= sim
DOCS_OUT := out/docs

.PHONY: demo profile-demo test test-full bench docs clean install

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PY) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --disable-pip-version-check -e ".[$(EXTRAS)]"
	touch $(STAMP) $(DEMO_STAMP)

$(DEMO_STAMP): pyproject.toml
	test -x $(BIN)/python || $(PY) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --disable-pip-version-check -e ".[$(DEMO_EXTRAS)]"
	touch $(DEMO_STAMP)

$(DOCS_STAMP): $(STAMP)
	$(BIN)/python -m pip install --quiet --disable-pip-version-check -e ".[$(EXTRAS),docs]"
	touch $(DOCS_STAMP)

install: $(STAMP)

demo: $(DEMO_STAMP)
	$(BIN)/bipedlab reproduce --out out

# The demo with each report section's wall and CPU seconds and the wall time in all (on stderr).
profile-demo: $(DEMO_STAMP)
	$(BIN)/bipedlab reproduce --out out --timings

# Lint first (ruff: the configuration is in pyproject.toml), then the whole suite on every core
# (pytest-xdist; a test module's tests stay on one worker, so a module's fixtures are computed once);
# the slowest tests are listed at the end. PYTEST_WORKERS=0 runs it in this one process.
PYTEST_WORKERS ?= auto
PYTEST_ARGS := -q -n $(PYTEST_WORKERS) --dist loadscope --durations=15
test: $(STAMP)
	$(BIN)/ruff check bipedlab tests benchmarks examples docs/conf.py
	$(BIN)/python -m pytest $(PYTEST_ARGS)

test-full: $(STAMP)
	BIPEDLAB_FULL=1 $(BIN)/python -m pytest $(PYTEST_ARGS)

bench: $(STAMP)
	$(BIN)/python benchmarks/bench_passive.py
	$(BIN)/python benchmarks/bench_lipm.py
	$(BIN)/python benchmarks/bench_controller.py

# The site, warnings as errors. The generated API pages and the environment are made afresh each time
# (-E), so a page of a removed name cannot linger and a warning cannot hide in a cached page.
docs: $(DOCS_STAMP)
	rm -rf docs/api/generated $(DOCS_OUT)
	$(BIN)/sphinx-build -E -W --keep-going -q -b html docs $(DOCS_OUT)
	@echo "documentation: $(DOCS_OUT)/index.html"

clean:
	rm -rf $(VENV) out .pytest_cache docs/api/generated
