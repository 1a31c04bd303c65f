"""The opspace_controller and dynamics_coefficients parameter files (parameters.yaml,
dynamics_parameters.yaml) hold values the Python declarations used to take from the code: those
stay equal to the code's constants."""
import pytest

from opspace_controller.coeff_msg import ROBOTS
from opspace_controller.dynamics_node import SCHEMA as DYNAMICS
from opspace_controller.force_law import EXPLICIT_FORCE_LAWS, STRATEGIES
from opspace_controller.schema import SCHEMA as OPSPACE
from opspace_controller.task import TaskGains


def decl(schema, name):
    return next(d for d in schema.decls if d.name == name)


@pytest.mark.parametrize("schema", [OPSPACE, DYNAMICS], ids=["opspace_controller", "dynamics_coefficients"])
def test_robot_choices_are_the_robots_with_coefficients(schema):
    assert list(decl(schema, "robot").choices) == list(ROBOTS)


def test_strategy_and_explicit_force_law_choices_are_the_laws():
    assert list(decl(OPSPACE, "strategy").choices) == list(STRATEGIES)
    assert list(decl(OPSPACE, "explicit_force_law").choices) == list(EXPLICIT_FORCE_LAWS)


@pytest.mark.parametrize("gain", ["kp", "kv", "kf_p", "kf_i", "kv_f"])
def test_gain_defaults_are_task_gains_defaults(gain):
    assert decl(OPSPACE, gain).default == list(map(float, getattr(TaskGains(), gain)))
