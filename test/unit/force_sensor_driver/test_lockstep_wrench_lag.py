"""The lockstep wrench contract holds for every preset of ``fgraph up``: opspace_controller waits at
plant sample t_k for a wrench acquired after t_k - ``lockstep_wrench_delay``; the sensor driver must
be able to deliver one by t_k, or the graph stalls for the whole wall-clock wait on that sample
(issue 34: the paper preset's 3-of-4 decimation at the 6 ms default)."""
from pathlib import Path

import pytest

from force_graph_bringup import up as bringup
from force_graph.params import Parameters, load_schema
from force_sensor_driver.acquisition import worst_wrench_lag_s
from force_sensor_driver.decimation import parse_decimation
from force_sensor_driver.lord_stream import LordStream
from force_sensor_driver.stage import stream_config
from opspace_controller.schema import SCHEMA as OPSPACE

DRIVER = load_schema(Path(__file__).resolve().parents[3] / "force_sensor_driver" / "parameters.yaml")


def _lag(driver_params: dict, plant_period_s: float) -> float:
    p = DRIVER.declare(Parameters(overrides=driver_params))
    cfg = stream_config(p)
    return worst_wrench_lag_s(LordStream(cfg), parse_decimation(p.decimation), plant_period_s,
                              t0_s=-p.tare_sets * cfg.period_s)


@pytest.mark.parametrize("preset", sorted(p.stem for p in bringup.PRESETS.glob("*.yaml")))
def test_each_preset_waits_for_a_wrench_the_driver_can_deliver(preset):
    params = bringup.graph_parameters(preset, None, "lockstep")
    lag = _lag(params["force_sensor_driver"], float(params["sim_plant"].get("control_period", 0.002)))
    delay = OPSPACE.declare(Parameters(overrides=params["opspace_controller"])).lockstep_wrench_delay
    assert lag < delay, f"{preset}: the newest wrench can be {lag * 1e3:.2f} ms old, the wait is for {delay * 1e3} ms"


def test_the_papers_decimation_outlasts_the_default_wait():
    """Keeping 3 of 4 sets at 416 Hz leaves 4.8 ms gaps: with the 8th-transfer delay a sample can find
    its newest wrench 6.3 ms old, past the 6 ms default (every set: 3.9 ms)."""
    default = OPSPACE.declare(Parameters()).lockstep_wrench_delay
    assert _lag({"decimation": "300hz"}, 0.002) > default > _lag({"decimation": "all"}, 0.002)
    assert _lag({"decimation": "300hz"}, 0.002) == pytest.approx(0.0063, abs=2e-4)
