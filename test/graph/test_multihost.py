"""Several hosts (issue 17 item 6): the torque loop split across three network namespaces joined by
veth pairs (made here with ``ip netns``, root only), Cyclone on unicast peers at those private
addresses only (force_graph/netns.py): sim_plant on host 0; torque_servo, the recorder and a watch
probe on host 1; the square-wave commander on host 2.  The lockstep run gives the same actuator
commands as the same graph on one host (within tolerance: which sample the commander's first
answer is for depends on discovery), and cutting host 2's link (``ip link set down``) triggers the
servo's watchdog path: exactly 0 V from (command_timeout + 1) T + ramp_time after the last command.
The namespaces are deleted in a finally."""
import os
import re
import signal
import sys

import numpy as np
import pytest

from force_graph_bringup.commanders import commander_argv
from force_graph import bag
from force_graph.clock import stamp_to_ns
from force_graph.launch import Graph, fgraph_argv, node_argv
from force_graph.netns import Topology

PERIOD_NS = 2_000_000
STATED_NS = int(round(((3.0 + 1) * 0.002 + 0.05) * 1e9))    # torque_servo defaults: 3 periods, 50 ms ramp
N_COMPARE = 600
TOPICS = ["/actuator_command", "/joint_torque_command"]
WATCH = [sys.executable, "-c", "import sys; from force_graph.fault_inject import watch_main as m; sys.exit(m())",
         "/actuator_command=force_graph_msgs/msg/ActuatorCommand",
         "/joint_torque_command=force_graph_msgs/msg/JointTorqueCommand"]


def _watch(proc, topic: str) -> tuple[int, int]:
    """(messages, matched writers) of ``topic`` from the watch probe's latest line."""
    for line in reversed(proc.lines):
        m = re.search(re.escape(topic) + r" n=(\d+) pubs=(\d+)", line)
        if m:
            return int(m.group(1)), int(m.group(2))
    return 0, 0


def _run_loop(start, graph_of, bag_dir, cut=None):
    """Start recorder, watcher, servo, commander, plant via ``start(role, argv, label)``; run until
    N_COMPARE actuator commands; optionally cut; return the bag's (stamp, volts) and command stamps."""
    rec = start("servo", fgraph_argv("bag", "record", "-o", str(bag_dir), "--flush-interval", "0.2", *TOPICS),
                "recorder")
    g1 = graph_of("servo")
    g1.wait(lambda: any(line.startswith("recording to") for line in rec.lines), 30, "recorder start")
    watch = start("servo", WATCH, "watch")
    start("servo", node_argv("torque_servo", params={"mode": "lockstep", "lockstep_command_wait": 0.5,
                                                       "diagnostics_period": 0.5}), "torque_servo")
    start("commander", commander_argv("/", {"control_period": 0.002}), "commander")
    g1.wait(lambda: _watch(watch, "/joint_torque_command")[1] >= 1, 60, "the commander seen from the servo's host")
    g1.wait(lambda: all(any(f"'{t}'" in line for line in rec.lines) for t in TOPICS), 60, "recorder subscriptions")
    start("plant", node_argv("sim_plant", params={"mode": "lockstep", "robot": "rig_free", "seed": 0,
                                                    "lockstep_timeout": 0.05, "diagnostics_period": 0.5}), "sim_plant")
    g1.wait(lambda: _watch(watch, "/actuator_command")[0] >= N_COMPARE, 120, f"{N_COMPARE} actuator commands")
    if cut is not None:
        cut()
        lines = len(watch.lines)                          # two fresh watch lines: what crossed is counted
        g1.wait(lambda: len(watch.lines) >= lines + 3, 10, "watch lines after the cut")
        n_cmd = _watch(watch, "/joint_torque_command")[0]
        n_act = _watch(watch, "/actuator_command")[0]
        g1.wait(lambda: _watch(watch, "/actuator_command")[0] >= n_act + 200, 60, "the loop going on after the cut")
        assert _watch(watch, "/joint_torque_command")[0] == n_cmd           # no commands across the cut
    for role in ("plant", "servo", "commander"):          # every node still up (the cut is not a crash)
        graph_of(role).check_alive()
    rec.signal(signal.SIGINT)
    assert rec.popen.wait(30) == 0, rec.output()
    act, cmd = [], []
    for topic, _t, msg in bag.read(bag_dir, TOPICS):
        (act.append((stamp_to_ns(msg.header.stamp), tuple(msg.voltage))) if topic == TOPICS[0]
         else cmd.append(stamp_to_ns(msg.header.stamp)))
    return act, cmd


def _window(act, lo_s=0.6, hi_s=1.1):
    d = {t: u[0] for t, u in act}
    ks = [k for k in range(int(lo_s * 500), int(hi_s * 500)) if k * PERIOD_NS in d]
    return ks, np.array([d[k * PERIOD_NS] for k in ks])


@pytest.mark.timing      # the 5 % rms comparison hangs on discovery timing: 7.9-12.6 % beside busy processes
@pytest.mark.skipif(os.geteuid() != 0, reason="network namespaces need root (ip netns add)")
def test_torque_loop_across_three_namespaces_matches_one_host_and_a_cut_trips_the_watchdog(domain_id, tmp_path):
    # ---- one host (loopback) --------------------------------------------------------------------
    with Graph(domain_id, log=lambda name, line: None) as g:
        one, _ = _run_loop(lambda role, argv, label: g.start_command(argv, label), lambda role: g, tmp_path / "one")

    # ---- three hosts ----------------------------------------------------------------------------
    topo = Topology(f"t{domain_id}{os.getpid() % 1000}")
    graphs = {}
    try:
        reason = topo.up()
        if reason:
            pytest.skip(reason)
        host = {"plant": 0, "servo": 1, "commander": 2}
        for role, i in host.items():
            graphs[role] = Graph(domain_id, log=lambda name, line: None, env=topo.env(i))
        for i in range(3):                                    # nothing but lo and the links made here
            assert set(topo.interfaces(i)) <= {"lo", "veth0", "br0", "port0", "port2"}, topo.interfaces(i)
            assert "AllowMulticast>false" in topo.config(i) and "127.0.0.1" not in topo.config(i)
        multi, cmd = _run_loop(lambda role, argv, label: graphs[role].start_command(
            topo.exec_argv(host[role], argv), label), lambda role: graphs[role], tmp_path / "multi",
            cut=lambda: topo.cut(2))
    finally:
        for g in graphs.values():
            g.stop_all()
        topo.down()

    ks_one, u_one = _window(one)
    ks_multi, u_multi = _window(multi)
    assert ks_one == ks_multi and len(ks_one) > 200               # the same samples answered
    rms = np.sqrt(np.mean(u_one ** 2))
    diff = np.abs(u_multi - u_one)
    print(f"multihost vs one host: rms diff {np.sqrt(np.mean(diff ** 2)):.4g} V of rms {rms:.4g} V, "
          f"max {diff.max():.4g} V, equal from k={ks_one[int(np.max(np.nonzero(diff)[0], initial=-1)) + 1]}"
          if diff[-1] == 0 else f"multihost vs one host: rms diff {np.sqrt(np.mean(diff ** 2)):.4g} V, not converged")
    assert np.sqrt(np.mean(diff ** 2)) < 0.05 * rms, (diff.max(), rms)     # within 5 % rms over 0.6-1.1 s
    # the cut: no command crossed it; the servo ramped and holds exactly 0 V (plant time)
    t_last = max(cmd)
    after = [u for t, u in multi if t > t_last + STATED_NS]
    assert len(after) > 100 and all(u == (0.0,) for u in after), after[:5]
