"""The sim_plant node's plant from its parameters, and the realtime catch-up rule (pure)."""
from __future__ import annotations

import numpy as np

from sim_plant.contact import ContactEnvironment, Plane
from sim_plant.plant import ModelMismatch, Plant, PlantConfig
from sim_plant.rig import RigAsPlant


def build_plant(p) -> tuple:
    """(plant, joint names, q0 [rad], amplifier rated input per joint [V]) for the node's parameters
    ``p`` (``sim_plant/parameters.yaml``): the PUMA 560 with its contact plane and model mismatch, or
    Pfeffer's joint-3 rig.  ValueError for a control period that is not whole internal steps or a
    q0 of the wrong length."""
    plant, names, home, u_max = _plant(p)
    plant.steps_per_period(p.control_period)
    q0 = np.asarray(p.q0 or home, dtype=float)
    if q0.size != len(names):
        raise ValueError(f"parameter 'q0': need {len(names)} elements, got {q0.size}")
    return plant, names, q0, u_max


def _plant(p) -> tuple:
    if p.robot != "puma560":
        rig = RigAsPlant(p.robot.removeprefix("rig_"), p.rate_hz, p.seed)
        return rig, rig.names, [0.0], rig.amp_limit
    plane = Plane(point=(0.0, 0.0, p.contact_height), stiffness=p.contact_stiffness,
                  damping=p.contact_damping, friction=p.contact_friction)
    mismatch = ModelMismatch(p.mismatch_inertia, p.mismatch_friction, p.mismatch_sensor_gain,
                             p.mismatch_spread, p.mismatch_seed)
    plant = Plant(PlantConfig(rigid=p.rigid, rate_hz=p.rate_hz, seed=p.seed, joint_limits=p.joint_limits,
                              contact=ContactEnvironment([plane] if p.contact_enabled else []),
                              mismatch=None if mismatch == ModelMismatch() else mismatch))
    names = [plant.model.names[i] for i in range(1, plant.nv + 1)]
    return plant, names, plant.config.robot.q_home, np.array([d.amp_limit for d in plant.drives])


def catch_up(elapsed_s: float, period_s: float, k: int, max_catchup: int) -> tuple[int, int, int]:
    """Realtime stepping: (periods to step now, of which late, periods to drop) when ``elapsed_s``
    of wall time have passed and ``k`` periods were stepped; at most ``max_catchup`` per tick."""
    lag = int(elapsed_s / period_s) - k
    late = max(lag - 1, 0)
    dropped = max(lag - max_catchup, 0)
    return lag - dropped, late, dropped


def command_fresh(latest: tuple[int, object] | None, t_ref_ns: int, timeout_ns: int) -> bool:
    """Realtime amplifier watchdog: the latest command ``(stamp [ns], volts)`` drives the amplifier
    when stamped within ``timeout_ns`` of ``t_ref_ns``, the newest state the plant published before
    this tick (the newest a controller can have answered).  Judged once per tick, so every period
    of a catch-up burst holds that command (ZOH) instead of timing out inside the burst."""
    return latest is not None and abs(t_ref_ns - latest[0]) <= timeout_ns


def answers(latest: tuple[int, object] | None, t_ref_ns: int) -> bool:
    """Realtime: the latest command answers the newest published state t_ref -- stamped t_ref, or
    later (a command not answering states, e.g. published by hand, counts as current)."""
    return latest is not None and latest[0] >= t_ref_ns


def deadline_misses(latest: tuple[int, object] | None, t_ref_ns: int, lag: int) -> int:
    """Realtime: of the ``lag`` periods stepped now, those without the answer to their own state --
    the torque loop's deadline misses.  Only the first period's state (t_ref, the newest published)
    can have been answered (``answers``)."""
    return max(lag - int(answers(latest, t_ref_ns)), 0)
