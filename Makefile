# force_graph — every target sets itself up (a .venv with the pinned dependencies).
# Outputs of demos, experiments and benchmarks go to out/ (ignored by git); the committed
# reference results change only through `make docs` and `make bags`.
VENV ?= .venv
PY := $(VENV)/bin/python
PYTHON ?= python3
STAMP := $(VENV)/.installed
OUT ?= out

.PHONY: setup demo demo-fig9 test test-fast test-portable test-timing test-repeat lint bench docs report bags clean

setup: $(STAMP)

$(STAMP): requirements.txt setup.py
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q -r requirements.txt
	$(PY) -m pip install -q --no-deps --no-build-isolation --config-settings editable_mode=compat -e .
	touch $(STAMP)

# Main job: a force-control task through the whole graph (five node processes + recorder, lockstep),
# commanded by topic publishes; summary on screen, plots, summary.json and the bag in out/demo.
demo: setup
	$(PY) -m experiments.demo.force_task --out $(OUT)/demo

# Pfeffer's Fig 9 square-wave torque test through the graph (sim_plant + torque_servo + commander).
demo-fig9: setup
	$(PY) -m experiments.pfeffer1989.demo --out $(OUT)/demo_fig9

# Two pytest-xdist workers, a test file to each in turn (a module's shared graph runs stay in one
# worker); each worker has its own DDS domains (force_graph/testing.py). TEST_WORKERS=0: one process.
TEST_WORKERS ?= 2
XDIST = $(if $(filter 0,$(TEST_WORKERS)),,-n $(TEST_WORKERS) --dist loadfile)
test: setup
	$(PY) -m pytest -q $(XDIST) --durations=15

# Results that hang on numpy/scipy's OpenBLAS kernels (which differ from CPU to CPU) must hold under
# other CPUs' kernels too: every test that asserts on floating-point results of a run (the experiment
# layer, the worked examples with the golden-bag replay, the lockstep graph runs) under the oldest
# x86-64 set (Prescott -> Katmai kernels, SSE3) and the AVX2 set (Haswell); docs/topics.md "Reproducible where".
PORTABLE_CORES ?= Prescott Haswell
PORTABLE_TESTS ?= test/experiments examples/tests test/graph/test_whole_graph.py \
	test/graph/test_torque_servo_node_graph.py test/graph/test_torque_servo_arm_graph.py \
	test/graph/test_opspace_press_graph.py test/graph/test_fgraph_up_lockstep.py
test-portable: setup
	@for core in $(PORTABLE_CORES); do echo "== OPENBLAS_CORETYPE=$$core"; \
	  OPENBLAS_CORETYPE=$$core $(PY) -m pytest -q $(XDIST) $(PORTABLE_TESTS) || exit 1; done

# The unit layer only: pure tests of each package, no processes (under 30 s).
test-fast: setup
	$(PY) -m pytest -q test/unit

# Wall-clock figures (rates, latencies) on this machine: informative, not in the default run.
test-timing: setup
	$(PY) -m pytest -q -m timing

# Issues 19 and 27: the suite 10 times in a row on a clean clone of HEAD beside nice-10 burners, one per core.
test-repeat:
	bash bench/repeat_suite.sh 10

lint: setup
	$(PY) -m ruff check .

bench: setup
	$(PY) bench/cdr_codec.py
	$(PY) bench/cpu_per_message.py --seconds 3
	$(PY) bench/dds_latency.py --seconds 10
	$(PY) bench/sim_rate.py --seconds 2 --graph
	$(PY) bench/sensor_stream.py --sets 5000 --realtime 2 --graph 5
	$(PY) bench/bag_throughput.py --seconds 5 --dds
	$(PY) bench/torque_loop.py --seconds 5
	$(PY) bench/routine_timing.py
	$(PY) bench/recorder_flood.py --seconds 3
	$(PY) bench/opspace_step.py
	$(PY) bench/graph_rates.py --seconds 10
	$(PY) bench/wakeup_cost.py --seconds 5
	$(PY) bench/holds_still.py --seconds 10
	$(PY) bench/holds_still.py --mode lockstep --seconds 12 --delay 1
	$(PY) bench/wrist_chatter.py

# Committed reference documentation: parameter tables from the nodes' declarations, experiment reports.
docs: setup
	$(PY) -m force_graph.tools.param_docs > docs/parameters.md
	$(PY) -m torque_servo.design > docs/experiments/torque_servo/design_report.txt
	$(PY) -m experiments.pfeffer1989.rig_report --out docs/experiments/torque_servo
	$(PY) -m experiments.pfeffer1989.full_arm --out docs/experiments/torque_servo/full_arm
	$(PY) -m experiments.pfeffer1989.fig9_arm_graph --out docs/experiments/torque_servo/full_arm/graph
	$(PY) -m experiments.pfeffer1989.fig9_graph --out docs/experiments/torque_servo/graph --bag $(OUT)/fig9_graph_bag

# Reproduction report: every experiment into docs/experiments/results/ (JSON kept), then
# docs/reproduction.md (about 25 min on 2 cores).  `python -m experiments.report --check` tests it is current.
report: setup
	$(PY) -m experiments.report --capture eq22
	$(PY) -m experiments.pfeffer1989.rig_report --out docs/experiments/results/pfeffer1989/rig
	$(PY) -m experiments.pfeffer1989.eq23_alternatives --out docs/experiments/results/pfeffer1989/eq23_alternatives
	$(PY) -m experiments.pfeffer1989.full_arm --out docs/experiments/results/pfeffer1989/full_arm
	$(PY) -m experiments.pfeffer1989.fig9_graph --out docs/experiments/results/pfeffer1989/fig9_graph --bag $(OUT)/pfeffer1989/fig9_graph/bag
	$(PY) -m experiments.pfeffer1989.fig9_arm_graph --out docs/experiments/results/pfeffer1989/fig9_arm_graph
	$(PY) -m experiments.khatib1987.decoupling --out docs/experiments/results/khatib1987/decoupling
	$(PY) -m experiments.khatib1987.fig4 --out docs/experiments/results/khatib1987/fig4
	$(PY) -m experiments.khatib1987.fig5 --out docs/experiments/results/khatib1987/fig5
	$(PY) -m experiments.khatib1987.force_square_wave --out docs/experiments/results/khatib1987/force_square_wave
	$(PY) -m experiments.khatib1987.impact --out docs/experiments/results/khatib1987/impact
	$(PY) -m experiments.khatib1987.inner_loop --out docs/experiments/results/khatib1987/inner_loop
	$(PY) -m experiments.khatib1987.rates --out docs/experiments/results/khatib1987/rates
	$(PY) -m experiments.volpe_khosla1993.comparison --out docs/experiments/results/volpe_khosla1993/comparison
	$(PY) -m experiments.volpe_khosla1993.velocity_study --out docs/experiments/results/volpe_khosla1993/velocity_study
	$(PY) -m experiments.volpe_khosla1993.graph_comparison --out docs/experiments/results/volpe_khosla1993/graph_comparison
	$(PY) -m experiments.report --capture routine_timing
	$(PY) -m experiments.lawrence1988.fig2_2 --out docs/experiments/results/lawrence1988/fig2_2
	$(PY) -m experiments.lawrence1988.impedance_limits --out docs/experiments/results/lawrence1988/impedance_limits
	$(PY) -m experiments.lawrence1988.design_gear --out docs/experiments/results/lawrence1988/design_gear
	$(PY) -m experiments.lawrence1988.verify_joint --out docs/experiments/results/lawrence1988/verify_joint
	$(PY) -m experiments.lawrence1988.verify_cartesian --out docs/experiments/results/lawrence1988/verify_cartesian
	$(PY) -m experiments.report

# Committed reference recordings in bags/ (see bags/README.md); their hashes in bags/SHA256SUMS.
bags: setup
	$(PY) -m experiments.pfeffer1989.fig9_graph --out $(OUT)/bags --bag bags/torque_servo_square_wave
	cd bags && sha256sum torque_servo_square_wave/* > SHA256SUMS

clean:
	rm -rf $(VENV) build install log *.egg-info
