"""Watchdog of the torque servo (force_graph issue 6, item 3): stale inputs -> ramp to zero torque.

Pure logic, driven by the node once per control period with the current time [s].

- inputs: ``command_received(t)`` on each *valid* JointTorqueCommand, ``sensor_received(t)``
  on each torque sensor sample, ``update(t)`` once per period;
- output: ``WatchdogStatus`` with ``scale`` in [0, 1] that the node multiplies into what it
  sends (the desired torque while the sensor is fresh, the amplifier command otherwise);
- state: last command / sensor times, ramp start, state name.

States: "waiting" (no command yet, scale 0), "ok" (scale 1), "ramping" (scale falls linearly
from its value at the fault to 0 over ``ramp_time_s``), "stopped" (scale 0), and with
``safe_hold`` (issue 17: the PUMA, whose gravity model the servo has) "safe_hold": the command
went stale while the torque sensor and the joint states (``states_received``) are fresh; the
status's ``hold`` weight rises linearly from 0 to 1 over ``ramp_time_s`` (the node sends
(1 - hold) * last good command + hold * gamma_hold, ``safe_hold.GravityHold``) and stays 1.
safe_hold -> "ramping" (scale 1 -> 0 over ``ramp_time_s``) when the sensor or the joint states
go stale too. Recovery: the first valid command after both inputs are fresh returns to "ok"
(from safe_hold too: no restart).

Stated times: with updates every period T, after the last valid command the scale is exactly 0
(without safe_hold), or the hold weight exactly 1 (with it), no later than
(command_timeout_periods + 1) T + ramp_time_s; from the first update that finds the joint states
older than ``state_timeout_s`` during safe_hold, the scale is exactly 0 after ramp_time_s (sensor:
one period after sensor_timeout_s, plus ramp_time_s, in every state).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class WatchdogConfig:
    """Watchdog timing."""

    period_s: float = 0.002
    """Control period T [s] (500 Hz default)."""
    command_timeout_periods: float = 3.0
    """A command older than this many periods is stale [-] (issue: 3 periods)."""
    sensor_timeout_s: float = 0.006
    """A torque sensor sample older than this is stale [s]."""
    ramp_time_s: float = 0.05
    """Time to ramp from full to zero torque once stale, or to blend into the safe hold [s]."""
    safe_hold: bool = False
    """Stale command with fresh sensor and joint states -> "safe_hold" instead of "ramping"."""
    state_timeout_s: float = 0.01
    """A joint state older than this is stale [s] (only the safe hold reads the joint states)."""

    def __post_init__(self) -> None:
        for name in ("period_s", "command_timeout_periods", "sensor_timeout_s", "ramp_time_s",
                     "state_timeout_s"):
            v = getattr(self, name)
            if not (np.isfinite(v) and v > 0):
                raise ValueError(f"WatchdogConfig.{name} must be finite and > 0, got {v!r}")


@dataclass(frozen=True)
class WatchdogStatus:
    """Result of one ``update``."""

    state: str
    """"waiting", "ok", "ramping" or "stopped"."""
    scale: float
    """Factor in [0, 1] to apply to the outgoing torque / command [-]."""
    reason: str
    """"" when ok, else "no command", "command stale", "sensor stale" (comma-joined)."""
    command_age_s: float
    """Age of the last valid command [s] (inf if none)."""
    sensor_age_s: float
    """Age of the last sensor sample [s] (inf if none)."""
    hold: float = 0.0
    """Weight [0, 1] of the safe-hold torque against the last good command ("safe_hold" only) [-]."""

    @property
    def sensor_stale(self) -> bool:
        """True if the fault includes a stale torque sensor (feedback must be dropped)."""
        return "sensor stale" in self.reason


class TorqueWatchdog:
    """Staleness detector with a linear ramp to zero torque."""

    def __init__(self, config: WatchdogConfig | None = None) -> None:
        self.config = config or WatchdogConfig()
        self.reset()

    def reset(self) -> None:
        """Forget all inputs; state "waiting"."""
        self._t_cmd = -np.inf
        self._t_sensor = -np.inf
        self._t_states = -np.inf
        self._hold_t0 = 0.0
        self._state = "waiting"
        self._ramp_t0 = 0.0
        self._ramp_s0 = 0.0
        self._scale = 0.0
        self._fresh_cmd = False

    @staticmethod
    def _check_time(t: float) -> float:
        if not np.isfinite(t):
            raise ValueError(f"watchdog: time must be finite, got {t!r}")
        return float(t)

    def command_received(self, t: float) -> None:
        """Record a valid command at time t [s] (invalid ones must not be reported)."""
        self._t_cmd = self._check_time(t)
        self._fresh_cmd = True

    def sensor_received(self, t: float) -> None:
        """Record a torque sensor sample at time t [s]."""
        self._t_sensor = self._check_time(t)

    def states_received(self, t: float) -> None:
        """Record a valid joint state (q, q_dot) at time t [s] (read by the safe hold only)."""
        self._t_states = self._check_time(t)

    def update(self, t: float) -> WatchdogStatus:
        """Advance to time t [s] and return the status for this period."""
        t = self._check_time(t)
        c = self.config
        cmd_age, sen_age = t - self._t_cmd, t - self._t_sensor
        reasons = []
        if not np.isfinite(self._t_cmd):
            reasons.append("no command")
        elif cmd_age > c.command_timeout_periods * c.period_s + 1e-12:
            reasons.append("command stale")
        if sen_age > c.sensor_timeout_s + 1e-12:
            reasons.append("sensor stale")
        states_stale = t - self._t_states > c.state_timeout_s + 1e-12
        if c.safe_hold and states_stale and reasons:
            reasons.append("joint states stale")
        if not reasons:
            if self._state in ("ok",) or self._fresh_cmd:
                self._state, self._scale = "ok", 1.0
        elif self._state == "ok" and c.safe_hold and reasons == ["command stale"]:
            self._state, self._hold_t0 = "safe_hold", t          # gravity holds the arm, not zero torque
        elif self._state == "ok" or (self._state == "safe_hold" and reasons != ["command stale"]):
            self._state, self._ramp_t0, self._ramp_s0 = "ramping", t, self._scale
        hold = 0.0
        if self._state == "safe_hold":
            frac = (t - self._hold_t0) / c.ramp_time_s
            hold = 1.0 if frac >= 1.0 - 1e-9 else frac
        if self._state == "ramping":
            frac = (t - self._ramp_t0) / c.ramp_time_s
            self._scale = 0.0 if frac >= 1.0 - 1e-9 else self._ramp_s0 * (1.0 - frac)
            if self._scale == 0.0:
                self._state = "stopped"
        elif self._state in ("stopped", "waiting"):
            self._scale = 0.0
        self._fresh_cmd = False
        return WatchdogStatus(self._state, self._scale, ", ".join(reasons), cmd_age, sen_age, hold)


class GuardedServo:
    """The servo law behind the watchdog, per control period (the node's ``_control``):
    fresh inputs -> law(scale * tau_d); safe_hold -> law((1 - w) tau_d + w gamma_hold(q, q_dot)) with
    the free compensators; a ramp after the safe hold scales the last hold torque down; stale
    sensor -> the last good command scaled down (no feedback); scale 0 -> exactly 0 V and the law
    reset.  ``transition`` is the new state name when the watchdog changed state this period (for
    the node to log and count)."""

    def __init__(self, law, watchdog: TorqueWatchdog, n: int, on_transition=None, hold=None):
        """``on_transition(old, new, reason)``: called when the watchdog changes state (log, count);
        ``hold(q, q_dot)``: gamma_hold [N m] (``safe_hold.GravityHold``), needed with ``safe_hold``."""
        if watchdog.config.safe_hold and hold is None:
            raise ValueError("a watchdog with safe_hold needs the hold torque (GravityHold)")
        self.law, self.wd, self._u_ok, self.on_transition = law, watchdog, np.zeros(n), on_transition
        self.hold, self._tau_hold, self._free = hold, None, np.zeros(n, dtype=bool)
        self.state, self.reason, self.transition = "waiting", "", None
        self.hold_torque = np.zeros(n)
        """The torque [N m] sent to the law in the last period of safe_hold (or its ramp)."""

    def __call__(self, t: float, tau_d: np.ndarray, constrained, tau_m: np.ndarray, js=None) -> np.ndarray:
        """One period at t [s]; ``js`` = (motor speed [rad/s], q [rad], q_dot [rad/s]) or None."""
        st = self.wd.update(t)
        self.transition = st.state if st.state != self.state else None
        if self.transition and self.on_transition is not None:
            self.on_transition(self.state, st.state, st.reason)
        self.state, self.reason = st.state, st.reason
        w = js[0] if js is not None else None
        if st.scale == 0.0:
            self.law.reset()
            self._tau_hold = None
            return np.zeros_like(self._u_ok)
        if st.sensor_stale:
            return st.scale * self._u_ok
        if st.state == "safe_hold":
            if js is not None and js[1] is not None:  # fresh by the watchdog; else the last hold torque
                self._tau_hold = (1.0 - st.hold) * np.asarray(tau_d, dtype=float) + st.hold * self.hold(js[1], js[2])
            elif self._tau_hold is None:
                self._tau_hold = np.asarray(tau_d, dtype=float).copy()
            self.hold_torque = self._tau_hold
            self._u_ok = self.law(self._tau_hold, tau_m, self._free, w)
        elif st.state == "ramping" and self._tau_hold is not None:      # the ramp after a safe hold
            self.hold_torque = st.scale * self._tau_hold
            self._u_ok = self.law(self.hold_torque, tau_m, self._free, w)
        else:
            self._tau_hold = None
            self._u_ok = self.law(st.scale * tau_d, tau_m, constrained, w)
        return self._u_ok
