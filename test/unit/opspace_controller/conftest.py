"""Shared fixtures of opspace_controller's unit tests."""
import pytest

from opspace_controller.dynamics import DynamicsCoefficientsLaw
from robot_models import puma560


@pytest.fixture(scope="module")
def puma():
    """The PUMA 560's coefficients law at tool0 (rotors as separate bodies: no motor inertia)."""
    return DynamicsCoefficientsLaw(puma560(with_motor_inertia=False), frame="tool0")
