"""sim_plant node: the simulated arm on the graph, and the graph's clock master.

Consumes  actuator_command          force_graph_msgs/ActuatorCommand  U [V] per joint (Pfeffer eq 17)
Produces  joint_states              sensor_msgs/JointState   encoder link angle [rad], speed [rad/s],
                                                             torque-sensor joint torque [N m]
          joint_torque_sensors/raw  TorqueSensorVoltages     V_s [V] (Pfeffer eq 18)
          sim/wrench, sim/contact   true wrist wrench (frame ft_sensor), contact state (PUMA only)
          /clock (CLOCK QoS), /diagnostics
All state topics of one period carry the plant time t_k = k * control_period, then /clock = t_k.

lockstep: after publishing t_k wait for the ActuatorCommand stamped t_k (wall timeout
``lockstep_timeout`` -> zero volts, counted), then integrate one period.  Stepping starts
once a controller is matched (a publisher on actuator_command, a reader of joint_states).
realtime: a wall-clock timer steps every period with the latest valid command; a command
older than ``command_timeout`` of plant time is stale -> zero volts (counted).
A command with NaN/inf, a wrong length or unknown/duplicate joint names is counted and
replaced by zero volts, never applied.  ``name`` may be empty (plant joint order).
/diagnostics keys: steps, sim_time [s], real_time_factor, step_load (share of wall time
integrating), overruns / dropped_periods (realtime), lockstep_timeouts, stale_command_periods,
rejected_nonfinite / rejected_length / rejected_names / rejected_stamp.
"""
from __future__ import annotations

import time
from types import SimpleNamespace

import numpy as np

from force_graph import qos
from force_graph.clock import ns_to_stamp, stamp_to_ns
from force_graph.node import Node, main_wrapper
from sim_plant import ContactEnvironment, Plane, Plant, PlantConfig, SingleJointRig
from sim_plant.encoder import quantise_angle

MAX_CATCHUP = 25
"""Realtime: most control periods stepped in one timer tick to catch up with wall time."""


class _Rig:
    """SingleJointRig behind the Plant calls the node makes (one joint, no wrench/contact)."""

    def __init__(self, link: str, rate_hz: float, seed: int):
        self.rig, self.names = SingleJointRig(link=link, rate_hz=rate_hz, seed=seed), ["joint3"]
        self.steps_per_period, self._prev = self.rig.steps_per_period, 0.0

    def reset(self, q0, preload_gravity=False):         # the bench has no gravity: nothing to preload
        self.rig.reset(float(q0[0]))
        d = self.rig.params
        self._prev = float(quantise_angle(np.array([d.gear_ratio * q0[0]]), d.encoder_counts)[0] / d.gear_ratio)
        return _reading(self._prev, 0.0, 0.0, 0.0)

    def step_control_period(self, u, period_s):
        o = self.rig.step_control_period(float(u[0]), period_s)
        vel, self._prev = (o.link_angle - self._prev) / period_s, o.link_angle   # encoder difference
        return _reading(o.link_angle, vel, o.torque_measured, o.sensor_voltage)


def _reading(pos, vel, tau, volt) -> SimpleNamespace:
    a = lambda x: np.array([x])
    return SimpleNamespace(position=a(pos), velocity=a(vel), torque_measured=a(tau),
                           torque_sensor_voltage=a(volt))


class SimPlantNode(Node):
    """Flexible-joint PUMA 560 (or Pfeffer's joint-3 rig) stepped per control period; publishes /clock."""

    def __init__(self, args=None):
        super().__init__("sim_plant", args=args)
        p = self.declare_parameter
        self.mode = p("mode", "lockstep", choices=("lockstep", "realtime"), description="stepping mode")
        robot = p("robot", "puma560", choices=("puma560", "rig_free", "rig_locked"),
                  description="PUMA 560 arm, or Pfeffer's joint-3 bench with the link free / locked")
        self.period = p("control_period", 0.002, unit="s", range=(1e-4, 1.0), description="ZOH command period")
        rate = p("rate_hz", 5000.0, unit="Hz", range=(100.0, 1e6), description="internal integration rate")
        rigid = p("rigid", False, description="infinitely stiff shafts (PUMA only)")
        seed = p("seed", 0, range=(0, 2**31 - 1), description="sensor-noise seed (repeatable runs)")
        self.lockstep_timeout = p("lockstep_timeout", 2.0, unit="s", range=(1e-3, 3600.0),
                                  description="lockstep: wall time to wait for a command, then zero volts")
        cmd_timeout = p("command_timeout", 0.0, unit="s", range=(0.0, 10.0),
                        description="realtime: plant-time age of a stale command (0: 3 control periods)")
        contact = p("contact.enabled", False, description="horizontal contact plane (PUMA only)")
        plane = Plane(point=(0.0, 0.0, p("contact.height", 0.0, unit="m", range=(-2.0, 2.0),
                                         description="plane height z in world")),
                      stiffness=p("contact.stiffness", 1e4, unit="N/m", range=(1.0, 1e7),
                                  description="normal stiffness"),
                      damping=p("contact.damping", 30.0, unit="N s/m", range=(0.0, 1e5),
                                description="normal damping"),
                      friction=p("contact.friction", 0.3, range=(0.0, 5.0), description="Coulomb coefficient"))
        q0 = p("q0", [], unit="rad", range=(-7.0, 7.0), description="initial link angles ([]: robot home)")
        preload = p("preload_gravity", True, description="start with shafts twisted by g(q0) (equilibrium "
                                                         "under gravity-compensating volts)")
        diag_period = p("diagnostics_period", 1.0, unit="s", range=(0.01, 60.0),
                        description="/diagnostics period")
        if self.clock.sim:
            raise ValueError("sim_plant is the clock master: use_sim_time must be false")
        if robot == "puma560":
            env = ContactEnvironment([plane] if contact else [])
            self.plant = Plant(PlantConfig(rigid=rigid, rate_hz=rate, seed=seed, contact=env))
            self.names = [self.plant.model.names[i] for i in range(1, self.plant.nv + 1)]
            home = self.plant.config.robot.q_home
        else:
            self.plant = _Rig(robot.removeprefix("rig_"), rate, seed)
            self.names, home = self.plant.names, [0.0]
        self.plant.steps_per_period(self.period)          # ValueError unless whole internal steps
        q0 = np.asarray(q0 if q0 else home, dtype=float)
        if q0.size != len(self.names):
            raise ValueError(f"q0 must have {len(self.names)} elements, got {q0.size}")
        self._zero = np.zeros(len(self.names))
        self._index = {n: i for i, n in enumerate(self.names)}
        self.period_ns = int(round(self.period * 1e9))
        self.cmd_timeout_ns = int(round((cmd_timeout or 3 * self.period) * 1e9))
        self.wrench = robot == "puma560"
        self.k, self._latest, self._since, self._t_wall0, self._busy = 0, None, None, None, 0.0
        self.pub_js = self.create_publisher("sensor_msgs/msg/JointState", "joint_states", qos.DEFAULT)
        self.pub_raw = self.create_publisher("force_graph_msgs/msg/TorqueSensorVoltages",
                                             "joint_torque_sensors/raw", qos.DEFAULT)
        if self.wrench:
            self.pub_wrench = self.create_publisher("geometry_msgs/msg/WrenchStamped", "sim/wrench")
            self.pub_contact = self.create_publisher("force_graph_msgs/msg/ContactState", "sim/contact")
        self.pub_clock = self.create_publisher("rosgraph_msgs/msg/Clock", "/clock", qos.CLOCK)
        self.sub = self.create_subscription("force_graph_msgs/msg/ActuatorCommand", "actuator_command",
                                            self._on_command, qos.DEFAULT)
        for key in ("steps", "overruns", "dropped_periods", "lockstep_timeouts", "stale_command_periods",
                    "rejected_nonfinite", "rejected_length", "rejected_names", "rejected_stamp"):
            self.diagnostics.count(key, 0)                 # listed from the start, even when zero
        self.create_timer(diag_period, self._report)       # before start(): values are fresh when published
        self.diagnostics.start(diag_period)
        self._out = self.plant.reset(q0, preload_gravity=preload)
        if self.mode == "realtime":
            self._start()                                  # anchor before the timer's first deadline
            self.create_timer(self.period, self._tick)
        else:
            self.create_timer(min(0.01, self.lockstep_timeout / 4), self._poll)

    # ------------------------------------------------------------------ commands
    def _volts(self, msg) -> np.ndarray:
        """The command as volts in plant joint order; zero volts (counted) when invalid."""
        u = np.asarray(msg.voltage, dtype=float)
        if u.size != len(self.names) or (msg.name and len(msg.name) != u.size):
            self.diagnostics.count("rejected_length")
            return self._zero
        if not np.all(np.isfinite(u)):
            self.diagnostics.count("rejected_nonfinite")
            return self._zero
        if msg.name:
            idx = [self._index.get(n, -1) for n in msg.name]
            if -1 in idx or len(set(idx)) != len(idx):
                self.diagnostics.count("rejected_names")
                return self._zero
            u = u[np.argsort(idx)]
        return u

    def _on_command(self, msg) -> None:
        stamp = stamp_to_ns(msg.header.stamp)
        if self.mode == "realtime":
            self._latest = (stamp, self._volts(msg))
        elif self._since is None or stamp != self.k * self.period_ns:
            self.diagnostics.count("rejected_stamp")     # late (after a timeout), duplicate or foreign
        else:
            self._advance(self._volts(msg))

    # ------------------------------------------------------------------ stepping
    def _poll(self) -> None:
        """Lockstep: start once a controller is matched; apply zero volts after a timeout."""
        if self._since is None:
            if self.pub_js.matched_count and self.sub.publisher_count:
                self._start()
        elif time.monotonic() - self._since > self.lockstep_timeout:
            self.diagnostics.count("lockstep_timeouts")
            self._advance(self._zero)

    def _tick(self) -> None:
        """Realtime: catch plant time up to wall time, stepping with the latest fresh command."""
        lag = int((time.monotonic() - self._anchor) / self.period) - self.k
        if lag > 1:
            self.diagnostics.count("overruns", lag - 1)             # periods stepped late
        if lag > MAX_CATCHUP:                                      # too far behind: let plant time slip
            self.diagnostics.count("dropped_periods", lag - MAX_CATCHUP)
            self._anchor += (lag - MAX_CATCHUP) * self.period
            lag = MAX_CATCHUP
        for _ in range(lag):
            t = self.k * self.period_ns
            if self._latest is not None and 0 <= t - self._latest[0] <= self.cmd_timeout_ns:
                self._advance(self._latest[1])
            else:
                self.diagnostics.count("stale_command_periods")
                self._advance(self._zero)

    def _start(self) -> None:
        self._t_wall0 = self._anchor = time.monotonic()
        self._publish()

    def _advance(self, u: np.ndarray) -> None:
        t0 = time.perf_counter()
        self._out = self.plant.step_control_period(u, self.period)
        self._busy += time.perf_counter() - t0
        self.k += 1
        self.diagnostics.count("steps")
        self._publish()

    def _publish(self) -> None:
        """State at t_k on every topic, then /clock = t_k (the lockstep contract order)."""
        o, t = self._out, self.k * self.period_ns
        js = self.pub_js.msg_type(name=list(self.names), position=o.position.tolist(),
                                  velocity=o.velocity.tolist(), effort=o.torque_measured.tolist())
        raw = self.pub_raw.msg_type(name=list(self.names), voltage=o.torque_sensor_voltage.tolist())
        msgs = [(self.pub_js, js), (self.pub_raw, raw)]
        if self.wrench:
            w = self.pub_wrench.msg_type()
            w.header.frame_id = "ft_sensor"
            (w.wrench.force.x, w.wrench.force.y, w.wrench.force.z) = o.wrench_force.tolist()
            (w.wrench.torque.x, w.wrench.torque.y, w.wrench.torque.z) = o.wrench_torque.tolist()
            c = self.pub_contact.msg_type(in_contact=bool(o.in_contact), penetration=float(o.penetration),
                                          normal_force=float(o.normal_force))
            c.header.frame_id = "world"
            if o.in_contact:
                c.surface, c.normal.z = "plane", 1.0
                (c.point.x, c.point.y, c.point.z) = self.plant.tool_tip_position().tolist()
            msgs += [(self.pub_wrench, w), (self.pub_contact, c)]
        for pub, m in msgs:
            ns_to_stamp(t, m.header.stamp)
            pub.publish(m)
        clk = self.pub_clock.msg_type()
        ns_to_stamp(t, clk.clock)
        self.pub_clock.publish(clk)
        self._since = time.monotonic()

    def _report(self) -> None:
        """Real-time factor (plant time / wall time since stepping began), load and overruns."""
        wall = time.monotonic() - self._t_wall0 if self._t_wall0 is not None else 0.0
        sim = self.k * self.period
        d = self.diagnostics
        d.set("mode", self.mode)
        d.set("sim_time", f"{sim:.6f}")
        d.set("real_time_factor", f"{sim / wall:.4f}" if wall > 0 else "0")
        d.set("step_load", f"{self._busy / wall:.4f}" if wall > 0 else "0")
        bad = sum(d.counters[k] for k in ("rejected_nonfinite", "rejected_length", "rejected_names"))
        timeouts = d.counters["lockstep_timeouts"] + d.counters["stale_command_periods"]
        d.status(1 if bad or timeouts else 0, f"{bad} rejected commands, {timeouts} zero-volt periods"
                 if bad or timeouts else "ok")


def main(argv=None) -> int:
    return main_wrapper(lambda a: SimPlantNode(a), argv)


if __name__ == "__main__":
    raise SystemExit(main())
