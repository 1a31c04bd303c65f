"""The integrator tests the tool tip against the surfaces at every internal step only while it can
reach one within the control period (integrator.REACH_MARGIN): the skip must change no bit of the
motion, the contact forces or the sensor readings -- through approaches, impacts and lift-offs on
a stiff plane and on a box."""
import numpy as np
import pytest

from sim_plant.build import ContactEnvironment, Plane, Plant, PlantConfig
from sim_plant.contact import Box

Q0 = [0.0, 0.785398, -3.14159, 0.0, -0.785398, 0.0]     # tool tip 0.5575 m above the base


def _run(surface, every_step: bool, monkeypatch) -> tuple[np.ndarray, int]:
    plant = Plant(PlantConfig(contact=ContactEnvironment([surface])))
    if every_step:
        monkeypatch.setattr(plant._core, "_may_touch", lambda q, v, n: True)
    plant.reset(Q0)
    rng, rows = np.random.default_rng(3), []
    for k in range(1200):                       # a slow nod of the shoulder and wrist, with noise
        u = plant.gravity_comp_voltage(plant._core.q) + np.array([0, 1.0, -1.0, 0, 0.6, 0]) * np.sin(k / 150.0)
        o = plant.step_control_period(u + rng.normal(size=6) * 0.05, 0.002)
        rows.append(np.concatenate([o.q_true, o.v_true, o.motor_angle_true, o.contact_force_world, o.wrench_force,
                                    [o.in_contact, o.penetration]]))
    rows = np.array(rows)
    return rows, int(rows[:, -2].sum())


@pytest.mark.parametrize("surface", [Plane(point=(0, 0, 0.552), stiffness=1e6),
                                     Box(center=(0.0, 0.0, 0.3), half_extents=(0.9, 0.9, 0.252), stiffness=1e5)],
                         ids=["plane", "box"])
def test_skipping_far_steps_changes_no_bit(surface, monkeypatch):
    skipped, touched = _run(surface, False, monkeypatch)
    tested, touched_too = _run(surface, True, monkeypatch)
    assert 50 < touched < 1100 and touched == touched_too          # contact comes and goes
    assert (skipped.view(np.uint64) == tested.view(np.uint64)).all()


def test_clearance_is_the_distance_to_the_solid():
    plane = Plane(point=(0, 0, 0.1), normal=(0, 0, 2.0))
    assert plane.clearance(np.array([3.0, 1.0, 0.35])) == pytest.approx(0.25)
    assert plane.clearance(np.array([0.0, 0.0, 0.05])) < 0
    box = Box(center=(0.5, 0.0, 0.1), half_extents=(0.1, 0.1, 0.1), yaw=np.pi / 2)
    assert box.clearance(np.array([0.5, 0.0, 0.15])) == 0.0                       # inside
    assert box.clearance(np.array([0.5, 0.0, 0.5])) == pytest.approx(0.3)         # above the top face
    assert box.clearance(np.array([0.7, 0.2, 0.1])) == pytest.approx(np.hypot(0.1, 0.1))   # off a vertical edge
