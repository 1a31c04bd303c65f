"""sim_plant node as a real process: lockstep protocol, bad commands, timeouts, realtime rate.

A probe Node in the test process plays the controller: it answers each /joint_states of a
lockstep plant with one ActuatorCommand stamped with that state's stamp.  Several plants
run side by side in namespaces (their /clock remapped), so one start-up serves all checks.
"""
import math
import subprocess
import time

import numpy as np
import pytest

from force_graph import qos
from force_graph.clock import ns_to_stamp, stamp_to_ns
from force_graph.launch import node_argv, run_fgraph
from force_graph.node import Node
from robot_models import PUMA560_JOINTS, puma560, sized_torque_sensors
from robot_models.wrist_frames import WristFrames
from sim_plant import Plant, PlantConfig
from sim_plant.tool import ToolParams
from sim_plant.transmission import puma560_drives
from fixtures.graph_probe import diagnostics as _diagnostics

PERIOD_NS = 2_000_000
NAMES = list(PUMA560_JOINTS)
GAINS = np.array([x.gain for x in sized_torque_sensors(puma560_drives())])
"""g_s [V/(N m)] of each joint's torque sensor (robot data: sized to the joint)."""
N_GC, N_ANSWERS = 50, 110          # gravity-compensated periods, then zero / bad volts


class Controller:
    """Answers the lockstep plant in namespace ``ns`` with ``plan(k) -> (names, volts, stamp_offset)``
    for the first ``n_answers`` states, then with ``tail`` (if given) for ever."""

    def __init__(self, probe: Node, ns: str, plan, n_answers: int, tail=None):
        self.plan, self.n_answers, self.answered, self.tail = plan, n_answers, 0, tail
        self.states, self.clock = [], []
        probe.create_subscription("sensor_msgs/msg/JointState", f"{ns}/joint_states", self.states.append)
        probe.create_subscription("rosgraph_msgs/msg/Clock", f"{ns}/clock",
                                  lambda m: self.clock.append(stamp_to_ns(m.clock)), qos.CLOCK.replace(depth=1000))
        self.pub = probe.create_publisher("force_graph_msgs/msg/ActuatorCommand", f"{ns}/actuator_command")
        self.raw, self.wrench = [], []
        probe.create_subscription("force_graph_msgs/msg/TorqueSensorVoltages", f"{ns}/joint_torque_sensors/raw",
                                  self.raw.append)
        probe.create_subscription("geometry_msgs/msg/WrenchStamped", f"{ns}/sim/wrench", self.wrench.append)

    def pump(self) -> bool:
        """Answer every state not yet answered (once our writer is matched); True when done."""
        limit = len(self.states) if self.tail else min(len(self.states), self.n_answers)
        while self.answered < limit and self.pub.matched_count:
            step = self.plan(self.answered) if self.answered < self.n_answers else self.tail
            if step is not None:                       # None: stay silent (lockstep timeout)
                names, volts, offset = step
                cmd = self.pub.msg_type(name=list(names), voltage=[float(v) for v in volts],
                                        sequence=self.answered)
                ns_to_stamp(stamp_to_ns(self.states[self.answered].header.stamp) + offset, cmd.header.stamp)
                self.pub.publish(cmd)
            self.answered += 1
        return len(self.states) >= self.n_answers + 1

    def arrays(self, field: str) -> np.ndarray:
        return np.array([getattr(s, field) for s in self.states[: self.n_answers + 1]])


def _start_plant(graph, ns: str, **params):
    base = {"mode": "lockstep", "seed": 5, "diagnostics_period": 0.2}
    return graph.start("sim_plant", namespace=ns, params={**base, **params},
                       remaps={"/clock": f"{ns}/clock"}, label=ns)


def test_lockstep_protocol_gravity_bad_commands_timeouts_and_repeatability(graph, domain_id):
    plant = Plant(PlantConfig())
    u_gc = plant.gravity_comp_voltage(plant.config.robot.q_home)    # from the pure Plant API
    assert np.abs(u_gc).max() > 0.5
    zero = np.zeros(6)

    def reference(k):                   # gravity compensation, then zero volts
        return (NAMES, u_gc, 0) if k < N_GC else (NAMES, zero, 0)

    bad_cycle = [
        (NAMES, [math.nan, 0, 0, 0, 0, 0], 0),          # NaN
        (NAMES, [0, math.inf, 0, 0, 0, 0], 0),          # inf
        (NAMES[:5], [1.0] * 5, 0),                      # wrong length
        (NAMES[:5] + ["joint7"], [1.0] * 6, 0),         # unknown joint name
        (["joint1"] * 6, [1.0] * 6, 0),                 # duplicate names
        ([], [2.0] * 7, 0),                             # wrong length, no names
    ]

    def bad(k):                         # same start (names reversed), then only bad or missing commands
        if k < N_GC:
            return NAMES[::-1], u_gc[::-1], 0
        j = k - N_GC
        if j in (7, 30):
            return None                                 # silent -> lockstep timeout
        if j == 15:
            return NAMES, [3.0] * 6, 1                  # stamp of no state -> ignored, then timeout
        return bad_cycle[j % len(bad_cycle)]

    n_bad = [sum(1 for j in range(N_ANSWERS - N_GC) if j not in (7, 15, 30) and j % 6 == i) for i in range(6)]

    def rig(k):
        return ["joint3"], [1.0], 0

    with Node("probe", domain_id=domain_id, install_signal_handlers=False) as probe:
        diag = _diagnostics(probe)
        ctl = {"/a": Controller(probe, "/a", reference, N_ANSWERS),
               "/b": Controller(probe, "/b", bad, N_ANSWERS, tail=(NAMES, zero, 0)),
               "/c": Controller(probe, "/c", reference, N_ANSWERS),
               "/d": Controller(probe, "/d", reference, 20),
               "/r": Controller(probe, "/r", rig, 20)}
        _start_plant(graph, "/a", lockstep_timeout=60.0)         # holds once the probe stops answering
        _start_plant(graph, "/b", lockstep_timeout=0.5)          # answered for ever (tail): counters settle
        _start_plant(graph, "/c", lockstep_timeout=60.0)
        _start_plant(graph, "/d", lockstep_timeout=60.0, seed=6)
        _start_plant(graph, "/r", robot="rig_free")
        pump = lambda: all([c.pump() for c in ctl.values()])
        probe.spin(until=pump, timeout=40)
        graph.check_alive()
        assert pump(), {k: len(c.states) for k, c in ctl.items()}
        a, b, c, r = ctl["/a"], ctl["/b"], ctl["/c"], ctl["/r"]
        # no answer, no step: /a holds t_N
        probe.spin(until=lambda: pump() and False, timeout=0.4)
        assert len(a.states) == N_ANSWERS + 1

        want = lambda d: d.get("/a/sim_plant", {}).get("steps") == str(N_ANSWERS) and \
            int(d.get("/b/sim_plant", {}).get("steps", 0)) > N_ANSWERS
        probe.spin(until=lambda: pump() and want(diag), timeout=10)
        assert want(diag), ({k: len(c.states) for k, c in ctl.items()}, diag)
        db, da = dict(diag["/b/sim_plant"]), dict(diag["/a/sim_plant"])

    # exactly one control period per answer: stamps t_k = k * period, /clock carries the same times
    for ctrl in (a, b, c):
        stamps = [stamp_to_ns(s.header.stamp) for s in ctrl.states]
        assert stamps == [k * PERIOD_NS for k in range(len(stamps))]
        assert ctrl.clock == sorted(ctrl.clock) and set(ctrl.clock) <= set(stamps)
        assert len(ctrl.clock) >= 0.9 * len(stamps)                # best-effort topic
    assert a.states[0].name == NAMES

    # gravity-compensating volts hold the PUMA; zero volts let it fall
    pos = a.arrays("position")
    assert np.abs(pos[: N_GC + 1] - pos[0]).max() < 5e-5      # <= 1 encoder count (2e-5 rad at joint 6)
    assert abs(pos[-1][1] - pos[0][1]) > 5e-3, pos[-1] - pos[0]
    assert np.abs(a.arrays("effort")[0][1]) > 10.0                 # joint-2 sensor carries gravity

    # torque sensor volts (V_s = g_s gamma, 159 mV/N m) and the true wrist wrench, same stamps
    raw = {stamp_to_ns(m.header.stamp): m for m in a.raw}
    for st in a.states[::10]:
        m = raw[stamp_to_ns(st.header.stamp)]
        assert m.name == NAMES
        np.testing.assert_allclose(m.voltage, GAINS * np.array(st.effort), rtol=1e-12, atol=1e-15)
    w = a.wrench[0]
    assert w.header.frame_id == "ft_sensor" and stamp_to_ns(w.header.stamp) == 0
    f = np.array([w.wrench.force.x, w.wrench.force.y, w.wrench.force.z])
    assert abs(np.linalg.norm(f) - 0.57 * 9.81) < 1e-6                 # tool weight, Volpe & Khosla m_e

    # bad, stale and missing commands move the robot exactly as zero volts do
    for field in ("position", "velocity", "effort"):
        assert np.array_equal(b.arrays(field), a.arrays(field)), field
        assert np.array_equal(c.arrays(field), a.arrays(field)), field     # same seed, same commands
    d_eff = ctl["/d"].arrays("effort")
    assert not np.array_equal(d_eff, a.arrays("effort")[: len(d_eff)])    # another seed: other sensor noise
    assert int(db["rejected_nonfinite"]) == n_bad[0] + n_bad[1]
    assert int(db["rejected_length"]) == n_bad[2] + n_bad[5]
    assert int(db["rejected_names"]) == n_bad[3] + n_bad[4]
    assert int(db["rejected_stamp"]) == 1
    assert int(db["lockstep_timeouts"]) == 3
    for key in ("rejected_nonfinite", "rejected_length", "rejected_names", "rejected_stamp",
                "lockstep_timeouts"):
        assert da[key] == "0", key
    assert float(da["real_time_factor"]) > 0 and float(da["sim_time"]) == N_ANSWERS * PERIOD_NS / 1e9

    # the single-joint rig publishes one joint, and 1 V turns it
    assert r.states[-1].name == ["joint3"] and len(r.states[-1].position) == 1
    assert r.states[-1].position[0] > r.states[0].position[0] and r.states[-1].effort[0] != 0.0


def test_realtime_stamps_on_the_system_clock_and_applies_hand_commands(graph, domain_id):
    """Issue 10 item 3: realtime plant time is the system clock (no /clock), so a command stamped by
    hand (``fgraph topic pub ... {header: auto}``) is fresh on the shared clock and is applied."""
    with Node("probe", domain_id=domain_id, install_signal_handlers=False) as probe:
        diag = _diagnostics(probe)
        states, clock = [], []
        probe.create_subscription("sensor_msgs/msg/JointState", "/joint_states", states.append,
                                  qos.DEFAULT.replace(depth=1000))
        probe.create_subscription("rosgraph_msgs/msg/Clock", "/clock", clock.append, qos.CLOCK)
        graph.start("sim_plant", params={"mode": "realtime", "robot": "rig_free", "command_timeout": 0.1,
                                         "diagnostics_period": 0.2})
        probe.spin(until=lambda: len(states) > 10, timeout=20)
        pub = run_fgraph(["topic", "pub", "-r", "50", "-t", "40", "/actuator_command",
                          "force_graph_msgs/msg/ActuatorCommand", "{header: auto, name: [joint3], voltage: [3.0]}"],
                         domain_id)
        assert pub.returncode == 0, pub.stderr
        applied = lambda: int(diag.get("/sim_plant", {}).get("steps", 0)) > int(
            diag.get("/sim_plant", {}).get("stale_command_periods", 0)) + 50
        probe.spin(until=applied, timeout=10)
        graph.check_alive()
        d = diag["/sim_plant"]
    assert not clock                                           # realtime: no /clock unless asked
    stamps = np.array([stamp_to_ns(s.header.stamp) for s in states])
    gaps = np.diff(stamps)                                     # a period each, or whole periods dropped
    assert np.all(gaps > 0) and np.all(gaps % PERIOD_NS == 0), set(gaps)   # when the machine is overloaded
    assert (gaps // PERIOD_NS - 1).sum() <= int(d["dropped_periods"]), d
    assert abs(stamps[0] - time.time_ns()) < 60e9              # system clock, not plant time from 0
    assert applied(), d                                        # the hand commands drove the amplifier
    assert int(d["rejected_nonfinite"]) == int(d["rejected_length"]) == 0
    moved = abs(states[-1].position[0] - states[0].position[0])
    assert moved > 1e-3, moved                                 # 3 V on the free link turns it


@pytest.mark.timing
def test_realtime_holds_its_rate(graph, domain_id):
    with Node("probe", domain_id=domain_id, install_signal_handlers=False) as probe:
        diag = _diagnostics(probe)
        states = []
        probe.create_subscription("sensor_msgs/msg/JointState", "/joint_states", states.append)
        graph.start("sim_plant", params={"mode": "realtime", "diagnostics_period": 0.2})
        probe.spin(until=lambda: len(states) > 50, timeout=20)
        n_states = len(states)
        probe.spin(timeout=2.0)
        got_states = len(states) - n_states
        probe.spin(until=lambda: "/sim_plant" in diag, timeout=5)
    assert abs(got_states - 1000) <= 50, got_states          # 500 Hz over 2 s, within 5 %
    assert 0.9 < float(diag["/sim_plant"]["real_time_factor"]) < 1.1, diag


def test_bad_parameters_refused(domain_id):
    for ros, message in ((["-p", "mode:=fast"], "parameter 'mode'"),
                         (["-p", "q0:=[0.1, 0.2]"], "q0': need 6 elements"),
                         (["-p", "use_sim_time:=true"], "clock master")):
        proc = subprocess.run(node_argv("sim_plant") + ["--ros-args", *ros], capture_output=True, text=True,
                              timeout=30)
        assert proc.returncode == 2 and message in proc.stderr, proc.stderr


CONTACT_GAP, CONTACT_K, PUSH_N, CONTACT_STEPS = 1e-3, 1e4, 20.0, 400


def test_contact_force_and_sensor_wrench_at_rest_on_a_plane(graph, domain_id):
    """Lockstep PUMA with a plane 1 mm below the tool tip at q_home, pushed down by a probe controller
    (gravity-compensating volts + J^T f with f = 20 N down, from the pure Plant API): at rest /sim/contact
    reports contact with F_n = k p, and /sim/wrench (ft_sensor axes) = contact force + tool weight."""
    plant = Plant(PlantConfig())
    q0 = plant.config.robot.q_home
    plane_z = float(plant.tool_tip_position()[2]) - CONTACT_GAP           # just below the tip at start
    volt_per_nm = np.array([1.0 / (d.gear_ratio * d.torque_constant * d.amp_gain) for d in puma560_drives()])
    f_push = np.array([0.0, 0.0, -PUSH_N])                                 # force on the plane [N], world
    assert np.allclose(plant.gravity_comp_voltage(q0), volt_per_nm * plant.gravity_torque(q0))
    states, contacts, wrenches = [], {}, {}
    with Node("probe", domain_id=domain_id, install_signal_handlers=False) as probe:
        pub = probe.create_publisher("force_graph_msgs/msg/ActuatorCommand", "/actuator_command")

        def answer(js):                                # one command per state, stamped with its stamp
            states.append(js)
            q = np.array(js.position)
            u = plant.gravity_comp_voltage(q) + volt_per_nm * (plant.contact_jacobian(q).T @ f_push)
            cmd = pub.msg_type(name=list(js.name), voltage=u.tolist(), sequence=len(states))
            cmd.header.stamp = js.header.stamp
            pub.publish(cmd)

        probe.create_subscription("sensor_msgs/msg/JointState", "/joint_states", answer,
                                  qos.DEFAULT.replace(depth=100))
        by_stamp = lambda store: (lambda m: store.__setitem__(stamp_to_ns(m.header.stamp), m))  # noqa: E731
        probe.create_subscription("force_graph_msgs/msg/ContactState", "/sim/contact", by_stamp(contacts),
                                  qos.DEFAULT.replace(depth=100))
        probe.create_subscription("geometry_msgs/msg/WrenchStamped", "/sim/wrench", by_stamp(wrenches),
                                  qos.DEFAULT.replace(depth=100))
        graph.start("sim_plant", params={"mode": "lockstep", "lockstep_timeout": 60.0, "contact.enabled": True,
                                         "contact.height": plane_z, "contact.stiffness": CONTACT_K})
        done = lambda: len(states) > CONTACT_STEPS and len(contacts) > CONTACT_STEPS  # noqa: E731
        probe.spin(until=done, timeout=20)
        graph.check_alive()
        assert done(), (len(states), len(contacts))
    first, last = contacts[0], contacts[CONTACT_STEPS * PERIOD_NS]
    assert not first.in_contact and first.normal_force == 0.0              # starts 1 mm above the plane
    assert last.in_contact and last.surface == "plane" and last.header.frame_id == "world"
    assert (last.normal.x, last.normal.y, last.normal.z) == (0.0, 0.0, 1.0)
    # at rest: the last 50 periods agree within 0.1 %, and F_n = k p within 0.5 % (damping c v_n negligible)
    tail = [contacts[k * PERIOD_NS] for k in range(CONTACT_STEPS - 50, CONTACT_STEPS + 1)]
    fn = np.array([c.normal_force for c in tail])
    assert np.ptp(fn) < 1e-3 * fn.mean(), fn
    assert 0.8 * PUSH_N < last.normal_force < 1.05 * PUSH_N              # drive friction takes a little
    assert last.normal_force == pytest.approx(CONTACT_K * last.penetration, rel=5e-3)
    assert last.point.z == pytest.approx(plane_z - last.penetration, abs=1e-9)
    # /sim/wrench at t_N in ft_sensor axes: R^T (m_e g + F_c) and its moments about the sensor origin,
    # R from the pure wrist frames at the published angles; F_c = F_n z at rest (no friction)
    st = next(s for s in states if stamp_to_ns(s.header.stamp) == CONTACT_STEPS * PERIOD_NS)
    wrist, tool = WristFrames(puma560(with_motor_inertia=False)), ToolParams()
    # link angles = encoder angle - shaft twist gamma / (N^2 k_s), gamma from the joint torque sensors
    q_link = np.array(st.position) - np.array(st.effort) / np.array([d.gear_ratio**2 * d.shaft_stiffness
                                                                     for d in puma560_drives()])
    r, _ = wrist.sensor_pose(q_link)
    weight, f_c = r.T @ (tool.mass * wrist.gravity), r.T @ np.array([0.0, 0.0, last.normal_force])
    force = weight + f_c
    torque = np.cross([0.0, 0.0, tool.com_offset], weight) + np.cross([0.0, 0.0, tool.tip_offset], f_c)
    m = wrenches[CONTACT_STEPS * PERIOD_NS]
    assert m.header.frame_id == "ft_sensor"
    got_f = np.array([m.wrench.force.x, m.wrench.force.y, m.wrench.force.z])
    got_t = np.array([m.wrench.torque.x, m.wrench.torque.y, m.wrench.torque.z])
    assert np.abs(got_f - force).max() < 0.01, (got_f, force)            # N (twist from noisy torque sensors)
    assert np.abs(got_t - torque).max() < 5e-4, (got_t, torque)          # N m
    assert np.linalg.norm(got_f - weight) > 0.8 * PUSH_N                 # the contact is in the wrench


def test_lockstep_delay_applies_each_command_d_periods_later(graph, domain_id):
    """``lockstep_delay`` d: the command answering t_k drives the amplifier from t_(k+d), 0 V before.
    Two rigs at rest get the same answers (0 V, then 2 V from t_5): the delayed one's encoder path
    is the undelayed one's, d periods later, exactly."""
    d, n = 3, 40
    plan = lambda k: (["joint3"], [0.0 if k < 5 else 2.0], 0)    # noqa: E731
    with Node("probe", domain_id=domain_id, install_signal_handlers=False) as probe:
        ctl = {"/x": Controller(probe, "/x", plan, n), "/y": Controller(probe, "/y", plan, n)}
        _start_plant(graph, "/x", robot="rig_free", lockstep_timeout=60.0)
        _start_plant(graph, "/y", robot="rig_free", lockstep_timeout=60.0, lockstep_delay=d)
        pump = lambda: all([c.pump() for c in ctl.values()])    # noqa: E731
        probe.spin(until=pump, timeout=40)
        graph.check_alive()
        assert pump(), {k: len(c.states) for k, c in ctl.items()}
    x, y = ctl["/x"].arrays("position")[:, 0], ctl["/y"].arrays("position")[:, 0]
    assert x[-1] - x[0] > 1e-4                                    # 2 V turned the free link
    assert np.array_equal(y[d:], x[: n + 1 - d]), np.flatnonzero(y[d:] != x[: n + 1 - d])
    assert np.array_equal(y[: 5 + d + 1], np.full(5 + d + 1, y[0]))   # at rest until 2 V arrives at t_(5+d)


@pytest.mark.timing      # wall-clock: answers timed by the probe against the plant's ticks (fails beside load)
def test_realtime_answer_wait_lets_a_late_answer_drive_its_own_period(graph, domain_id):
    """sim_plant realtime ``answer_wait``: a controller whose answer comes after the period's tick
    (every other answer 1.2 periods after its state arrived, so 0.2 T or more after the tick; the
    probe adds a few ms) still drives that period when the answer comes within the wait; with no
    wait each such period is a deadline miss (``late_command_periods``).  Counted after start-up."""
    period, skip, n_states = 0.05, 10, 50
    delays = (0.3 * period, 1.2 * period)
    with Node("probe", domain_id=domain_id, install_signal_handlers=False) as probe:
        diag, pubs, states, due = _diagnostics(probe), {}, {}, []
        for ns, wait in (("/w", 0.45), ("/n", 0.0)):
            states[ns] = []
            pubs[ns] = probe.create_publisher("force_graph_msgs/msg/ActuatorCommand", f"{ns}/actuator_command")

            def answer(msg, ns=ns):
                states[ns].append(msg)
                cmd = pubs[ns].msg_type(name=["joint3"], voltage=[0.0], sequence=len(states[ns]))
                cmd.header.stamp = msg.header.stamp
                due.append((time.monotonic() + delays[len(states[ns]) % 2], ns, cmd))
            probe.create_subscription("sensor_msgs/msg/JointState", f"{ns}/joint_states", answer)
            graph.start("sim_plant", namespace=ns, label=ns, params={
                "mode": "realtime", "robot": "rig_free", "control_period": period, "answer_wait": wait,
                "command_timeout": 0.2, "diagnostics_period": 0.1})
        counts = lambda ns: {k: int(diag.get(f"{ns}/sim_plant", {}).get(k, 0))
                             for k in ("steps", "late_command_periods")}
        first, deadline = {}, time.monotonic() + 60
        while time.monotonic() < deadline:
            probe.spin_once(0.0005)
            now = time.monotonic()
            for item in sorted(d for d in due if d[0] <= now):   # the slow controller's answers
                due.remove(item)
                pubs[item[1]].publish(item[2])
            for ns in states:
                if ns not in first and counts(ns)["steps"] >= skip:
                    first[ns] = counts(ns)
            if len(first) == len(states) and all(counts(ns)["steps"] >= first[ns]["steps"] + n_states - skip
                                                 for ns in states):
                break
        graph.check_alive()
        d = {ns: {k: counts(ns)[k] - first[ns][k] for k in first[ns]} for ns in states}
    assert all(c["steps"] >= n_states - skip for c in d.values()), d
    assert d["/w"]["late_command_periods"] <= 0.15 * d["/w"]["steps"], d         # waited for: on time (a few
                                                                                # where the probe ran late)
    assert d["/n"]["late_command_periods"] >= 0.4 * d["/n"]["steps"], d          # every other period
