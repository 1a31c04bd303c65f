# force_graph — every target sets itself up (a .venv with the pinned dependencies).
VENV ?= .venv
PY := $(VENV)/bin/python
PYTHON ?= python3
STAMP := $(VENV)/.installed

.PHONY: setup demo test bench docs bags clean

setup: $(STAMP)

$(STAMP): requirements.txt setup.py
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q -r requirements.txt
	$(PY) -m pip install -q --no-deps --no-build-isolation -e .
	touch $(STAMP)

# Main job (until the whole-graph demo exists): Pfeffer Fig 9 through the graph
# (sim_plant + torque_servo + commander + recorder as processes), bag in bags/, plots in docs/experiments/.
demo: setup
	$(PY) -m torque_servo.demo

bench: setup
	$(PY) bench/cdr_codec.py
	$(PY) bench/dds_latency.py --seconds 10
	$(PY) bench/sim_rate.py --seconds 2 --graph
	$(PY) bench/sensor_stream.py --sets 5000 --realtime 2 --graph 5
	$(PY) bench/bag_throughput.py --seconds 5 --dds
	$(PY) bench/torque_loop.py --seconds 5

# Generated documentation: parameter tables from the nodes' declarations, experiment reports.
docs: setup
	$(PY) -m force_graph.tools.param_docs > docs/parameters.md
	$(PY) -m torque_servo.design > docs/experiments/torque_servo/design_report.txt
	$(PY) -m torque_servo.experiments
	$(PY) -m torque_servo.full_arm
	$(PY) -m torque_servo.arm_graph

# Reference recordings in bags/ (see bags/README.md).
bags: setup
	$(PY) -m torque_servo.graph_experiment

test: setup
	$(PY) -m pytest -q

clean:
	rm -rf $(VENV) build install log *.egg-info
