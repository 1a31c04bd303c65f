# force_graph — every target sets itself up (a .venv with the pinned dependencies).
VENV ?= .venv
PY := $(VENV)/bin/python
PYTHON ?= python3
STAMP := $(VENV)/.installed

.PHONY: setup demo test bench docs clean

setup: $(STAMP)

$(STAMP): requirements.txt setup.py
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q -r requirements.txt
	$(PY) -m pip install -q --no-deps --no-build-isolation -e .
	touch $(STAMP)

demo: setup
	$(PY) -m force_graph.demo

test: setup
	$(PY) -m pytest -q

bench: setup
	$(PY) bench/dds_latency.py

clean:
	rm -rf $(VENV) build install log *.egg-info
