# plate_saturation: `make demo` runs the mode-1 experiment, `make test` the test suite.
# Both create .venv/ with pinned PyPI packages (ROS 2 kilted wheels) on first use.

PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed
DEMO_OUT ?= runs/mode1-demo

# DDS never leaves this machine (override for a real multi-machine rig).
export ROS_AUTOMATIC_DISCOVERY_RANGE ?= LOCALHOST
export MPLBACKEND := Agg

.PHONY: setup demo test bench clean

setup: $(STAMP)

$(STAMP): requirements.txt setup.py package.xml
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --upgrade pip
	$(PY) -m pip install -r requirements.txt
	$(PY) -m pip install --no-deps -e .
	touch $(STAMP)

demo: setup
	rm -rf $(DEMO_OUT)
	$(VENV)/bin/plate-saturation run mode1 --out $(DEMO_OUT)

test: setup
	$(PY) -m pytest -q test

bench: setup
	$(PY) benchmarks/bench_graph.py

clean:
	rm -rf $(VENV) runs build *.egg-info
