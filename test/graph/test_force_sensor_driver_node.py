"""force_sensor_driver as a real process: set stream timing over DDS, wrench round trip, bad input.

A probe node in the test process plays sim_plant (/sim/wrench, /joint_states) and the consumers.
The true wrench comes from sim_plant.tool.sensor_wrench (the plant's own model), so the driver's
tool-weight compensation (eqs 28-33) and frame transform are checked against independent code.
"""

import subprocess
import time

import numpy as np
import pytest

from force_graph import qos
from force_graph.clock import ns_to_stamp, stamp_to_ns
from force_graph.launch import node_argv
from robot_models import puma560
from robot_models.wrist_frames import WristFrames
from force_graph.node import Node
from force_sensor_driver import Decimator, LordStream, LordStreamConfig, schedule_stats
from sim_plant.tool import ToolParams, sensor_wrench

OVERLOAD, GAP, DUP, INVALID = 1, 2, 4, 8
Q0 = np.array([0.0, -0.6, 0.9, 0.0, 0.5, 0.0])
Q1 = np.array([0.7, -0.3, 0.4, 1.1, -0.9, 0.6])
WRIST = WristFrames(puma560(with_motor_inertia=False))


def true_wrench(q, f_tip_world=np.zeros(3)) -> np.ndarray:
    """What sim_plant publishes on /sim/wrench at q: tool weight + tip force, sensor frame."""
    r, p = WRIST.sensor_pose(q)
    f, t = sensor_wrench(r, p, ToolParams(), WRIST.gravity, np.asarray(f_tip_world, float))
    return np.concatenate((f, t))


class Probe:
    """Publishes the plant's topics at 200 Hz and records the driver's output with receipt times."""

    def __init__(self, domain_id):
        self.node = Node("probe", domain_id=domain_id, install_signal_handlers=False)
        n = self.node
        self.wrench_pub = n.create_publisher("geometry_msgs/msg/WrenchStamped", "/sim/wrench")
        self.js_pub = n.create_publisher("sensor_msgs/msg/JointState", "/joint_states")
        self.tare_pub = n.create_publisher("std_msgs/msg/Empty", "/force_sensor_driver/tare")
        self.gauges, self.wrenches, self.diags = [], [], []
        rec = lambda store: (lambda m: store.append((time.time_ns(), m)))  # noqa: E731  (listener thread)
        n.create_subscription("force_graph_msgs/msg/StrainGauges", "/ft_sensor/gauges", rec(self.gauges),
                              qos.SENSOR_DATA, inline=True)
        n.create_subscription("geometry_msgs/msg/WrenchStamped", "/ft_sensor/wrench", rec(self.wrenches),
                              qos.SENSOR_DATA, inline=True)
        n.create_subscription("diagnostic_msgs/msg/DiagnosticArray", "/diagnostics", self.diags.append)
        self.truth, self.frame, self.q = None, "ft_sensor", None
        n.create_timer(0.005, self.publish)

    def publish(self):
        if self.q is not None:
            self.js_pub.publish(self.js_pub.msg_type(name=list(WRIST.joint_names), position=self.q.tolist()))
        if self.truth is not None:
            msg = self.wrench_pub.msg_type()
            ns_to_stamp(time.time_ns(), msg.header.stamp)
            msg.header.frame_id = self.frame
            f, t = msg.wrench.force, msg.wrench.torque
            f.x, f.y, f.z, t.x, t.y, t.z = (float(v) for v in self.truth)
            self.wrench_pub.publish(msg)

    def wait(self, cond, timeout, what):
        self.node.spin(until=cond, timeout=timeout)
        assert cond(), f"timed out waiting for {what}"

    def wait_sets(self, n, pred=lambda g: True, timeout=10.0):
        """Wait for n more gauge sets satisfying pred; returns them."""
        start = len(self.gauges)
        hits = lambda: [g for _, g in self.gauges[start:] if pred(g)]  # noqa: E731
        self.wait(lambda: len(hits()) >= n, timeout, f"{n} gauge sets")
        return hits()

    def wrench_array(self, since=0):
        return np.array([[m.wrench.force.x, m.wrench.force.y, m.wrench.force.z,
                          m.wrench.torque.x, m.wrench.torque.y, m.wrench.torque.z]
                         for _, m in self.wrenches[since:]])

    def counter(self, key):
        for arr in reversed(self.diags):
            for st in arr.status:
                if st.name == "/force_sensor_driver":
                    return {kv.key: kv.value for kv in st.values}.get(key)
        return None


@pytest.fixture
def probe(domain_id):
    p = Probe(domain_id)
    yield p
    p.node.destroy()


def start_driver(graph, probe, **params):
    proc = graph.start("force_sensor_driver", params={"diagnostics_period": 0.2, **params})
    graph.wait_for_topic("/ft_sensor/gauges", publishers=1, timeout=20)
    probe.wait(lambda: probe.wrench_pub.matched_count >= 1 and probe.js_pub.matched_count >= 1, 20, "matching")
    return proc


def test_set_rate_clumping_decimation_and_age(graph, probe):
    """5 s at the paper's 416 Hz: stamps and transfer offsets match the parameters within 2 %, no set lost;
    the 300 Hz policy delivers 312 Hz; every wrench is at least one clump old on arrival."""
    cfg = LordStreamConfig()
    probe.q, probe.truth = Q0, true_wrench(Q0)
    proc = start_driver(graph, probe, decimation="300hz", input_timeout=1.0)  # robust to a loaded host
    probe.wait(lambda: len(probe.wrenches) > 0, 10, "first valid wrench (tare done)")
    g0, w0, t_start = len(probe.gauges), len(probe.wrenches), time.time_ns()
    probe.node.spin(until=lambda: time.time_ns() - t_start > 5.0e9, timeout=6.0)
    gauges = [m for _, m in probe.gauges[g0:]]
    assert proc.alive

    stamps = np.array([stamp_to_ns(m.header.stamp) for m in gauges]) * 1e-9
    offsets = np.array([m.transfer_offset for m in gauges], dtype=float)
    st = schedule_stats(stamps, stamps[:, None] + offsets, cfg.period_s)
    assert st.set_rate_hz == pytest.approx(416.0, rel=0.02)
    assert st.transfers_per_s == pytest.approx(3328.0, rel=0.02)
    assert st.mean_gap_s == pytest.approx(cfg.mean_gap_s, rel=0.02)
    assert st.mean_clump_s == pytest.approx(7 * cfg.mean_gap_s, rel=0.02)
    assert st.jitter_p99_s < 1e-6                  # stamps come from the sensor clock, not the host
    assert np.all(offsets[:, 1:] - offsets[:, :-1] >= min(cfg.transfer_gaps_s) - 1e-7)
    # arrivals per wall-clock second: test_wall_clock_rate_and_age_on_a_quiet_machine (behind timing);
    # beside two nice-10 burners the unprivileged driver streamed 395 sets per wall second
    seqs = np.array([m.sequence for m in gauges])
    assert np.all(np.diff(seqs) >= 1) and len(seqs) >= 0.99 * (seqs[-1] - seqs[0] + 1)
    assert not [m.flags for m in gauges if m.flags]

    # decimation: 3 of every 4 sets by sequence number -> 312 Hz, each wrench stamped as its set
    seq_of = {stamp_to_ns(m.header.stamp): m.sequence for m in gauges}
    wr = probe.wrenches[w0:]
    w_stamps = np.array([stamp_to_ns(m.header.stamp) for _, m in wr])
    inside = [s for s in w_stamps if stamps[0] * 1e9 <= s <= stamps[-1] * 1e9]
    assert (len(inside) - 1) / (stamps[-1] - stamps[0]) == pytest.approx(312.0, rel=0.02)
    dec = Decimator.paper_300hz()
    assert all(s in seq_of and dec.keeps(seq_of[s]) for s in inside)
    # age at the consumer: never younger than START -> 8th transfer (840 us minimum); no backlog (the
    # median under AGE_NO_BACKLOG_S; a few ms on a quiet machine, 23.5 ms beside two nice-10 burners:
    # the wall-clock bound of 20 ms is test_wall_clock_rate_and_age_on_a_quiet_machine, behind `timing`)
    age = np.array([t - stamp_to_ns(m.header.stamp) for t, m in wr]) * 1e-9
    assert age.min() > cfg.first_transfer_delay_s + sum(cfg.transfer_gaps_s)
    assert np.median(age) < AGE_NO_BACKLOG_S, np.median(age)
    assert all(m.header.frame_id == "ft_sensor" for _, m in wr)


AGE_NO_BACKLOG_S = 0.25
"""A median wrench age above this [s] means wrenches queue up behind a backlog, not a slow wake-up."""


@pytest.mark.timing      # wall-clock: a loaded host slows the stream (395 Hz) and ages the wrench (23.5 ms)
def test_wall_clock_rate_and_age_on_a_quiet_machine(graph, probe):
    """On a quiet machine the stream keeps the paper's 416 sets per wall-clock second (within 2 %) and a
    wrench reaches its consumer within 20 ms (median over 3 s): the driver answers each clump of
    transfers as it completes."""
    cfg = LordStreamConfig()
    probe.q, probe.truth = Q0, true_wrench(Q0)
    start_driver(graph, probe, input_timeout=1.0)
    probe.wait(lambda: len(probe.wrenches) > 0, 10, "first valid wrench (tare done)")
    w0, t_start = len(probe.wrenches), time.time_ns()
    probe.node.spin(until=lambda: time.time_ns() - t_start > 3.0e9, timeout=4.0)
    t_end = time.time_ns()
    arrived = sum(t_start <= t < t_end for t, _ in probe.gauges)
    assert arrived / ((t_end - t_start) * 1e-9) == pytest.approx(416.0, rel=0.02)
    age = np.array([t - stamp_to_ns(m.header.stamp) for t, m in probe.wrenches[w0:]]) * 1e-9
    assert len(age) > 1000 and age.min() > cfg.first_transfer_delay_s + sum(cfg.transfer_gaps_s)
    assert np.median(age) < 0.02, np.median(age)


def test_known_wrench_after_tare_and_tool_compensation(graph, probe):
    """Tare at Q0, move to Q1 and push at the tip: base_link output = the tip force and its moment
    about the base origin; a ~/tare request in contact is refused (it would zero the real force),
    one after the contact is released is done; a flood of tare requests never silences the sensor."""
    f_tip = np.array([3.0, -2.0, -12.0])
    probe.q, probe.truth = Q0, true_wrench(Q0)
    start_driver(graph, probe, output_frame="base_link", tare_sets=64)
    probe.wait(lambda: len(probe.wrenches) > 0, 10, "tare at Q0")
    probe.q, probe.truth = Q1, true_wrench(Q1, f_tip)
    probe.wait_sets(60)                             # joint state and wrench at Q1 have arrived
    n0 = len(probe.wrenches)
    probe.wait(lambda: len(probe.wrenches) >= n0 + 200, 10, "200 wrenches at Q1")
    w = probe.wrench_array(n0)
    _, p_tip = WRIST.tip_pose(Q1)
    expected = np.concatenate((f_tip, np.cross(p_tip, f_tip)))
    assert np.abs(w[:, :3].mean(0) - expected[:3]).max() < 0.1       # N (noise 0.1 N rms per set)
    assert np.abs(w[:, 3:].mean(0) - expected[3:]).max() < 0.1       # N m, levers ~1 m
    assert 0.05 < w[:, 2].std() < 0.3                                # the sensor noise is there
    assert all(m.header.frame_id == "base_link" for _, m in probe.wrenches[n0:])

    probe.tare_pub.publish(probe.tare_pub.msg_type())
    probe.wait(lambda: (probe.counter("tare_refused_contact") or "0") == "1", 10, "tare refused in contact")
    n1 = len(probe.wrenches)
    probe.wait(lambda: len(probe.wrenches) >= n1 + 100, 10, "wrenches after the refused tare")
    assert np.abs(probe.wrench_array(n1)[:, :3].mean(0) - f_tip).max() < 0.1      # the contact force stays

    probe.truth = true_wrench(Q1)                   # contact released: the tare is done
    probe.wait_sets(60)
    probe.tare_pub.publish(probe.tare_pub.msg_type())
    probe.wait(lambda: probe.counter("taring") == "False" and (probe.counter("tare_requests") or "0") == "2"
               and (probe.counter("tare_refused_contact") or "0") == "1", 10, "tare request done")
    flood_from, n2 = len(probe.wrenches), probe.counter("tare_ignored_busy")
    for _ in range(50):                             # 50 requests while the tare (64 sets) runs: ignored
        probe.tare_pub.publish(probe.tare_pub.msg_type())
    probe.wait(lambda: len(probe.wrenches) >= flood_from + 200, 10, "wrenches through the tare flood")
    assert int(probe.counter("tare_ignored_busy")) > int(n2 or 0)
    assert np.abs(probe.wrench_array(len(probe.wrenches) - 100)[:, :3].mean(0)).max() < 0.1


def test_bad_input_is_flagged_never_published_and_node_survives(graph, probe):
    proc = start_driver(graph, probe, fault_drop=0.05, fault_duplicate=0.05)
    probe.truth = true_wrench(Q0)
    # no joint state yet: gauges flow, no wrench (orientation unknown), counted
    probe.wait_sets(50)
    assert not probe.wrenches
    probe.wait(lambda: int(probe.counter("no_orientation") or 0) > 0, 5, "no_orientation counted")
    probe.q = Q0
    probe.wait(lambda: len(probe.wrenches) >= 20, 10, "valid wrenches")

    bad_stamps = set()
    for truth, frame, flag in ((np.full(6, np.nan), "ft_sensor", INVALID),
                               (true_wrench(Q0), "tool0", INVALID),
                               (true_wrench(Q0, [0.0, 0.0, -500.0]), "ft_sensor", OVERLOAD)):
        probe.truth, probe.frame = truth, frame
        bad = probe.wait_sets(30, lambda g, f=flag: g.flags & f)
        bad_stamps |= {stamp_to_ns(g.header.stamp) for g in bad}
        assert all(g.gauges == [0] * 8 for g in bad if flag == INVALID)
    probe.truth, probe.frame = true_wrench(Q0), "ft_sensor"
    n0 = len(probe.wrenches)
    probe.wait(lambda: len(probe.wrenches) >= n0 + 50, 10, "wrenches after recovery")

    assert proc.alive
    assert not bad_stamps & {stamp_to_ns(m.header.stamp) for _, m in probe.wrenches}
    assert np.all(np.isfinite(probe.wrench_array()))
    # transport faults: a gap flag means the set before was never sent; a duplicate repeats a sequence
    seqs = [g.sequence for _, g in probe.gauges]
    sent = set(seqs)
    gaps = [g for _, g in probe.gauges if g.flags & GAP]
    dups = [(i, g) for i, (_, g) in enumerate(probe.gauges) if g.flags & DUP]
    assert gaps and dups
    assert all(g.sequence - 1 not in sent for g in gaps)
    assert all(g.sequence in seqs[:i] for i, g in dups)
    probe.wait(lambda: all(int(probe.counter(k) or 0) > 0 for k in
                           ("nan_input", "unknown_frame", "overload", "sequence_gap", "duplicate")),
               5, "bad-input counters in /diagnostics")


@pytest.mark.parametrize("ros, message", [
    (["-p", "preset:=modern", "-p", "set_rate:=500.0"], "modern preset runs at 1-7 kHz"),
    (["-p", "decimation:=2of3"], "parameter 'decimation'"),
    (["-p", "output_frame:=world"], "parameter 'output_frame'"),
])
def test_bad_parameters_refused(domain_id, ros, message):
    argv = node_argv("force_sensor_driver") + ["--ros-args", *ros]
    proc = subprocess.run(argv, capture_output=True, text=True, timeout=30)
    assert proc.returncode == 2 and message in proc.stderr and "Traceback" not in proc.stderr


# ----- sim time: the set stream is a pure function of the stamped inputs ----------------------------
SIM_PERIOD_NS, SIM_STEPS, SIM_SEED = 2_000_000, 1000, 7
SIM_TIP_FORCES = np.array([[0.0, 0.0, 0.0], [4.0, 0.0, -15.0], [0.0, -6.0, -30.0]])  # cycled per period [N]


def sim_truth(k: int) -> np.ndarray:
    """True wrench at plant time t_k = k * 2 ms: it changes every period (period k uses force k % 3)."""
    return true_wrench(Q0, SIM_TIP_FORCES[k % 3])


PREROLL_NS = int(round(32 / 416.0 * 1e9))
"""Sim time: the driver's pre-roll, tare_sets (32) set periods before the first true wrench."""


def expected_sim_gauges(first_ns: int, last_ns: int, held_offset: int = 0) -> dict:
    """The pure LordStream fed, set by set, the wrench of stamp <= set START (sample-and-hold by stamp);
    the sensor clock starts PREROLL_NS before the first true wrench, whose value the pre-roll sets hold.

    held_offset=-1 gives what a driver using the previous period's wrench would have produced."""
    stream = LordStream(LordStreamConfig(set_rate_hz=416.0, noise_force_n=0.1, seed=SIM_SEED))
    out = {}
    while True:
        stamp = first_ns - PREROLL_NS + int(round(stream.next_stamp() * 1e9))
        if stamp > last_ns:
            return out
        held = stamp // SIM_PERIOD_NS + held_offset if stamp >= first_ns else first_ns // SIM_PERIOD_NS
        gset = stream.acquire(sim_truth(held))
        out[gset.seq] = (stamp, gset.counts.tolist())


def test_sim_time_gauges_are_repeatable_and_use_the_wrench_of_their_stamp(graph, domain_id):
    """Two drivers under use_sim_time, fed one lockstep-like stream (per period: /joint_states,
    /sim/wrench, then /clock, all stamped t_k; the wrench changes every period), give bit-identical
    gauge sets, equal to the pure LordStream sampling the wrench of stamp <= each set's START."""
    runs = {"/a": [], "/b": []}
    with Node("probe", domain_id=domain_id, install_signal_handlers=False) as probe:
        js_pub = probe.create_publisher("sensor_msgs/msg/JointState", "/joint_states")
        w_pub = probe.create_publisher("geometry_msgs/msg/WrenchStamped", "/sim/wrench")
        clk_pub = probe.create_publisher("rosgraph_msgs/msg/Clock", "/clock", qos.CLOCK)
        diags = {}
        probe.create_subscription("diagnostic_msgs/msg/DiagnosticArray", "/diagnostics", lambda m: diags.update(
            {s.name: {kv.key: kv.value for kv in s.values} for s in m.status}))
        for ns, store in runs.items():
            probe.create_subscription("force_graph_msgs/msg/StrainGauges", f"{ns}/ft_sensor/gauges", store.append,
                                      qos.SENSOR_DATA.replace(depth=1000))
            graph.start("force_sensor_driver", namespace=ns, label=ns, remaps={
                "/ft_sensor/gauges": f"{ns}/ft_sensor/gauges", "/ft_sensor/wrench": f"{ns}/ft_sensor/wrench"},
                params={"use_sim_time": True, "seed": SIM_SEED, "diagnostics_period": 0.2})
        matched = lambda: min(p.matched_count for p in (js_pub, w_pub, clk_pub)) >= 2  # noqa: E731
        probe.spin(until=matched, timeout=20)
        assert matched(), "drivers not matched"
        k = [0]

        def step():  # one plant period in the lockstep order, as fast as the probe's 1 ms timer
            if k[0] >= SIM_STEPS:
                return
            k[0] += 1
            t = k[0] * SIM_PERIOD_NS
            js = js_pub.msg_type(name=list(WRIST.joint_names), position=Q0.tolist())
            w = w_pub.msg_type()
            w.header.frame_id = "ft_sensor"
            f, tq = w.wrench.force, w.wrench.torque
            f.x, f.y, f.z, tq.x, tq.y, tq.z = (float(v) for v in sim_truth(k[0]))
            clk = clk_pub.msg_type()
            for m in (js.header.stamp, w.header.stamp, clk.clock):
                ns_to_stamp(t, m)
            js_pub.publish(js)
            w_pub.publish(w)
            clk_pub.publish(clk)

        probe.create_timer(0.001, step)
        t_end = SIM_STEPS * SIM_PERIOD_NS
        expected = expected_sim_gauges(SIM_PERIOD_NS, t_end)     # sensor clock starts at the first wrench
        transfers = LordStream(LordStreamConfig(set_rate_hz=416.0, seed=SIM_SEED))
        last_seq = -1
        while transfers.next_stamp() * 1e9 + SIM_PERIOD_NS <= t_end:   # sets whose 8th transfer came by t_end
            g = transfers.acquire(np.zeros(6))
            if SIM_PERIOD_NS + g.transfer_times_s[-1] * 1e9 <= t_end:
                last_seq = g.seq
        done = lambda: k[0] >= SIM_STEPS and all(s and s[-1].sequence >= last_seq for s in runs.values())  # noqa
        probe.spin(until=done, timeout=15)
        graph.check_alive()
        probe.spin(until=lambda: all(ns + "/force_sensor_driver" in diags for ns in runs), timeout=3)
    assert done(), {ns: s[-1].sequence if s else None for ns, s in runs.items()}
    got = {ns: {m.sequence: (stamp_to_ns(m.header.stamp), list(m.gauges), m.flags) for m in s}
           for ns, s in runs.items()}
    a, b = got["/a"], got["/b"]
    assert min(len(a), len(b)) >= 0.98 * (last_seq + 1)          # best-effort topic: nearly all received
    common = sorted(set(a) & set(b))
    differ = [s for s in common if a[s] != b[s]]
    da, db = (diags.get(ns + "/force_sensor_driver", {}) for ns in runs)
    assert not differ, (len(differ), [(x, a[x], b[x]) for x in differ[:2]],       # bit-identical runs
                        {k: (da.get(k), db.get(k)) for k in sorted(set(da) | set(db)) if da.get(k) != db.get(k)})
    assert all(a[s][:2] == expected[s] for s in a)              # right stamp, right wrench, exact counts
    previous = expected_sim_gauges(SIM_PERIOD_NS, t_end, held_offset=-1)
    assert sum(previous[s][1] != expected[s][1] for s in expected) > 0.9 * len(expected)  # would be detected
    for ns in runs:
        d = diags[ns + "/force_sensor_driver"]
        assert "deferral_expired" not in d and "stale_input" not in d and "invalid_input" not in d, d
