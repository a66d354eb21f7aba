# drill_twin: the two set-up commands are `make demo` and `make test`.
# Each creates .venv if missing and installs the pinned dependencies (requirements.txt).
PYTHON ?= python3.11
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed

.PHONY: demo test bench paper venv clean

venv: $(STAMP)

$(STAMP): requirements.txt setup.py
	@command -v $(PYTHON) >/dev/null 2>&1 || { echo "error: $(PYTHON) not found (Python 3.11 is required)"; exit 2; }
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet pip==26.3  # PEP 660 editable installs (ROS's setup.cfg breaks `setup.py develop`)
	$(PY) -m pip install --quiet -r requirements.txt
	$(PY) -m pip install --quiet --no-deps --no-build-isolation -e .
	touch $(STAMP)

demo: $(STAMP)
	$(VENV)/bin/drill-twin demo --out out/demo

# one pytest-xdist worker per core, each in its own ROS domain; one file per worker, the
# longest first (test/conftest.py)
test: $(STAMP)
	$(PY) -m pytest -q -n auto --dist loadfile --no-loadscope-reorder test

bench: $(STAMP)
	$(PY) -m benchmarks

paper: $(STAMP)
	$(VENV)/bin/drill-twin paper --out docs/paper

clean:
	rm -rf $(VENV) out build *.egg-info
