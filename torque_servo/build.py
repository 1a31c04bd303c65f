"""The torque_servo node's law, watchdog and checks from its parameters (pure: no DDS)."""
from __future__ import annotations

from types import SimpleNamespace

from force_graph.params import Check
from robot_models import TorqueSensorParams
from robot_models import PUMA560_JOINTS
from torque_servo.full_arm import build_law
from torque_servo.safe_hold import GravityHold
from torque_servo.watchdog import GuardedServo, TorqueWatchdog, WatchdogConfig

CHECKS = [
    Check("eq23_printed is 500 Hz", lambda p: p.preset == "eq23_printed" and p.rate != 500.0
          and "preset 'eq23_printed' is eq (23) designed for 500 Hz: use rate:=500.0"),
    Check("puma560 designs", lambda p: p.robot == "puma560" and (
        tuple(p.joints) != PUMA560_JOINTS or p.preset != "redesigned" or p.rate not in (500.0, 1000.0))
        and f"robot 'puma560' needs joints {list(PUMA560_JOINTS)}, preset 'redesigned' and rate 500 or 1000 Hz"),
    Check("gravity hold needs a gravity model", lambda p: p.robot != "puma560" and p.stale_command_action
          == "gravity_hold" and f"stale_command_action 'gravity_hold' needs robot 'puma560' ({p.robot!r} has no "
          "gravity model): use 'zero' or 'auto'"),
    Check("torque limits per joint", lambda p: any(len(v) not in (0, len(p.joints)) for v in (
        p.torque_limit, p.torque_rate_limit)) and f"torque_limit / torque_rate_limit: one value per joint "
          f"({len(p.joints)}) or []"),
    Check("hold damping per joint", lambda p: len(p.hold_damping) not in (0, len(p.joints))
          and f"hold_damping: {len(p.hold_damping)} values for {len(p.joints)} joints (or [] for the default)")]
"""Cross-parameter checks of the node's schema (parameters.yaml)."""
SENSOR_RANGE_V = TorqueSensorParams().adc_range
"""|V_s| beyond the sensor's ADC full scale [V] is not a reading: refused like NaN."""


def safe_hold_on(p) -> bool:
    """stale_command_action: 'auto' is the gravity hold for the PUMA (robot data has g(q)), zero for the rig."""
    return p.stale_command_action == "gravity_hold" or (p.stale_command_action == "auto" and p.robot == "puma560")


WATCHDOG_LOOK_S = 0.004
"""Realtime: how often the sensor watchdog looks while the sensor is silent [s] (each sample pushes
its first look to sensor_timeout after it, >= 10 ms: no wake-up while samples flow)."""


def build(p, on_transition) -> SimpleNamespace:
    """law (servo_law or the PUMA's per-joint law), g_s [V/N m] and gear ratio N [-] per joint (eq 18),
    the watchdog (sensor and joint-state timeouts 0: 10 periods and at least 10 ms), the safe hold
    (``safe_hold.GravityHold``, PUMA) and the guarded servo."""
    law, g_s, gear = build_law(p.robot, p.preset, p.rate, p.computation_delay, p.friction_compensation,
                               len(p.joints), p.transport_delay)
    stale_s, hold_on = max(10.0 / p.rate, 0.01), safe_hold_on(p)
    wd = TorqueWatchdog(WatchdogConfig(1.0 / p.rate, p.command_timeout, p.sensor_timeout or stale_s, p.ramp_time,
                                       safe_hold=hold_on, state_timeout_s=p.joint_state_timeout or stale_s))
    hold = GravityHold.puma560(p.hold_tool, [float(d) for d in p.hold_damping], p.hold_damping_rate) \
        if hold_on else None
    return SimpleNamespace(law=law, g_s=g_s, gear=gear, wd=wd, n=len(p.joints), hold=hold,
                           stale="safe hold" if hold_on else "0 V",
                           servo=GuardedServo(law, wd, len(p.joints), on_transition, hold),
                           future_ns=max(int(round(10e9 / p.rate)), 50_000_000))


class JointStates:
    """/joint_states for the servo: (motor speed N q_dot [rad/s] for friction compensation, link q [rad]
    or None, link q_dot [rad/s]) in the node's joint order, or None if the velocities are refused.
    q is read only for the safe hold; a state without (valid) positions still feeds the friction
    compensation but is no joint state for the hold (a bad position is counted like a bad velocity)."""

    def __init__(self, order, gear, with_position: bool):
        self.order, self.gear, self.with_position = order, gear, with_position

    def take(self, msg):
        vel = self.order.take(msg.name, msg.velocity)
        if vel is None:
            return None
        pos = self.order.take(msg.name, msg.position) if self.with_position and len(msg.position) else None
        return self.gear * vel, pos, vel

    @staticmethod
    def for_hold(js) -> bool:
        """The state can feed the safe hold (it has positions)."""
        return js is not None and js[1] is not None
    # future_ns: lockstep, the farthest plausible command stamp beyond the newest sample


def status(d, servo, seq: int, mode: str, refused: int, armed: bool = True) -> None:
    """/diagnostics: mode, watchdog state, armed, commands published; WARN while the watchdog holds,
    ramps or stopped."""
    state = servo.state
    d.values.update(mode=mode, watchdog=state, commands_published=str(seq), armed=str(armed).lower())
    if servo.hold is not None:
        d.values["hold_torque"] = " ".join(f"{x:.3f}" for x in servo.hold_torque)
    fault = state in ("safe_hold", "ramping", "stopped")
    d.status(1 if fault else 0, f"watchdog {state}" + (f": {servo.reason}" if fault else "")
             + f", {refused} refused commands")


def watchdog_log(logger, diagnostics, ramp_s: float):
    """The watchdog's state changes as log lines; a trip (ok -> safe_hold or ramping) is counted
    (watchdog_trips), and so is each safe hold (safe_holds) and each hold that had to ramp to 0 V
    (safe_hold_ramps); the warnings at most once a second each (an overloaded machine trips often)."""
    diagnostics.counters.update(dict.fromkeys(("watchdog_trips", "safe_holds", "safe_hold_ramps"), 0))

    def on_transition(old: str, new: str, reason: str) -> None:
        if old == "ok" and new in ("safe_hold", "ramping"):
            diagnostics.count("watchdog_trips")
        if new == "safe_hold":
            diagnostics.count("safe_holds")
            logger.warn(f"watchdog: {reason}, blending into the safe hold g(q) - D q_dot in {ramp_s} s",
                        throttle_s=1.0)
        elif new == "ramping":
            if old == "safe_hold":
                diagnostics.count("safe_hold_ramps")
            logger.warn(f"watchdog: {reason}, ramping to zero torque in {ramp_s} s", throttle_s=1.0)
        else:
            logger.info(f"watchdog: {old} -> {new}")
    return on_transition
