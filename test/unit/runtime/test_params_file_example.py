"""The params file docs/parameters.md shows (force_graph.tools.param_docs) loads into each node it names
with no unknown parameter and no refused value."""
import re

import pytest

from force_graph.node import BUILTIN_PARAMETERS
from force_graph.params import Parameters
from force_graph.ros_args import load_params_file, unmatched_params_file
from force_graph.tools.param_docs import PARAMS_FILE_EXAMPLE


@pytest.fixture
def example(tmp_path):
    f = tmp_path / "graph.yaml"
    f.write_text(re.search(r"```yaml\n(.*?)```", PARAMS_FILE_EXAMPLE, re.S).group(1))
    return f


@pytest.mark.parametrize("node, module", [("opspace_controller", "opspace_controller.schema"),
                                          ("torque_servo", "torque_servo.node"), ("sim_plant", "sim_plant.node")])
def test_the_documented_params_file_loads_into_each_node(example, node, module):
    import importlib
    schema = importlib.import_module(module).SCHEMA
    params = Parameters(overrides=load_params_file(example, node))
    schema.declare(params)                                        # no refused value
    assert params.undeclared_overrides(BUILTIN_PARAMETERS) == []
    assert unmatched_params_file(example, node) is None


def test_a_node_the_file_does_not_name_is_told_unless_an_entry_is_for_every_node(example, tmp_path):
    assert unmatched_params_file(example, "force_sensor_driver") is None            # /** is for it too
    only = tmp_path / "only.yaml"
    only.write_text("torque_servo:\n  ros__parameters:\n    rate: 500.0\n")
    assert "has no entry for node '/force_sensor_driver'" in unmatched_params_file(only, "force_sensor_driver")
