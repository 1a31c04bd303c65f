"""The whole graph without a launch system (issue 16 item 4): five node processes on a test-unique
domain.  Lockstep runs are deterministic (two runs bit-identical); the demo task, shortened, meets
its thresholds; ``fgraph up`` brings the graph up and tears it down."""
import json
import math
import signal
import subprocess
import warnings

import pytest

from experiments.demo import force_task
from force_graph import bag, dds_config, qos
from force_graph.clock import stamp_to_ns
from force_graph.launch import fgraph_argv
from force_graph.node import Node


@pytest.fixture(scope="module")
def demo(module_domain_id, tmp_path_factory):
    """The short demo task, run once for the tests of this module: (records, bag folder)."""
    out = tmp_path_factory.mktemp("demo")
    return force_task.run(out, short=True, domain_id=module_domain_id), out / "bag"


def test_demo_task_short_meets_its_thresholds(demo):
    r, _ = demo
    s = force_task.summarize(r)
    for name in ("regulate -10 N", "step to -20 N"):
        assert s["phases"][name]["steady_error"] < force_task.PAPER["steady_error"], (name, s["phases"][name])
    assert s["phases"]["slide, hold -10 N"]["steady_error"] < 0.2, s["phases"]
    assert s["bounces_after_first_contact"] == 0, s
    # nothing commands motion while it regulates: the lateral force stays small (issue 31: the wrist's
    # chatter had slipped the stuck tip back and forth, +-3 N; now |F_xy| <= 0.54 N in the full demo)
    assert s["phases"]["regulate -10 N"]["lateral_max_n"] < 1.5, s["phases"]["regulate -10 N"]
    assert s["slide_x_error_m"] < 0.015, s            # the short slide (0.7 s for 4 cm) ends still settling
    assert s["recorder"]["lost"] == 0 and s["recorder"]["messages"] > 1000, s["recorder"]
    json.dumps(s, default=float)                     # the summary is serialisable as the demo writes it
    text = force_task.report(s)                      # each claim against the paper with its verdict
    rows = force_task.verdicts(s)
    assert [v[0] for v in rows] == ["force step -10 -> -20 N, 10-90 % rise", "steady force error, worst phase",
                                    "bounces after the first contact"]
    assert all(v[3].startswith(("meets", "misses")) and v[0] in text and v[3] in text for v in rows), text
    assert rows[2][3] == "meets" and rows[0][3] == "meets", rows       # the paper's step: no blend, < 20 ms
    # chatter, from the bag's /actuator_command (issue 31): each joint's sensor sized to its joint, and the
    # wrist joints a tip contact locks on their locked-link compensator in contact, no joint runs bang-bang
    # (before: 10 % / 29 % of joints 4 / 5 at +-10 V in the force task, 32 % of joint 6)
    a = s["actuator"]
    assert a["commands"] > 1000 and a["limit_v"] == [10.0] * 6 and "at +-U_max" in text, a
    for window in ("force_task", "whole_run"):
        w = a[window]
        assert w["samples"] > 300 and all(0.0 <= x <= 1.0 for x in w["saturated_share"]), (window, w)
        assert max(w["saturated_share"]) < 0.01 and all(x > 0 for x in w["u_std_v"]), (window, w)


def test_two_demo_runs_are_bit_identical(demo, domain_id, tmp_path):
    """Lockstep and every command (task spec, pose, force) applied at its stamp: a second run of the demo
    task -- five processes, the user's publishes at wall times of their own -- repeats the first exactly."""
    a = demo[0]["st"]
    b = force_task.run(tmp_path, short=True, domain_id=domain_id)["st"]
    assert sorted(a) == sorted(b) and len(a) > 500
    steps = force_task.script(True)[0]
    t_force = min(x.t for x in steps if x.what == "task_force")
    t_motion = min(x.t for x in steps if x.what == "task_motion" and x.t > t_force)
    window = (int(t_force * 1e9), int(t_motion * 1e9))         # the force task: the wrench is waited for
    for name, get in (("joint_torque", lambda m: list(m.joint_torque)), ("phase", lambda m: m.phase),
                      ("pose", lambda m: (m.pose.position.x, m.pose.position.y, m.pose.position.z)),
                      ("wrench", lambda m: m.wrench_measured.force.z), ("command", lambda m: m.force_command.force.z)):
        # in pure motion the controller does not wait for the wrench (it only reports the latest one)
        keys = [k for k in a if name != "wrench" or window[0] <= k <= window[1]]
        differ = [k for k in keys if get(a[k]) != get(b[k])]
        assert not differ, f"{name} differs in {len(differ)} states, first at t = {min(differ) * 1e-9:.4f} s"
    assert any(m.phase == 3 for m in a.values())      # it did reach force control: the run is not trivial


REPLAYED = ["/joint_states", "/dynamics/coefficients", "/ft_sensor/wrench", "/opspace/task_spec",
            "/opspace/pose_command", "/opspace/force_command"]
"""What opspace_controller consumes: replayed from the demo bag into a fresh controller."""


def test_demo_bag_replayed_into_a_fresh_controller_reproduces_its_commands(demo, graph, domain_id):
    """Every input opspace_controller had in the demo, played from the bag by `fgraph bag play`, makes a
    fresh controller (same parameters) answer with the very joint torques recorded: commands are applied
    at their stamps and lockstep answers depend on the inputs only, not on their arrival times."""
    _, bag_dir = demo
    recorded = {stamp_to_ns(m.header.stamp): list(m.torque)
                for _t, _r, m in bag.read(bag_dir, ["/joint_torque_command"])}
    assert len(recorded) > 500 and min(recorded) == 0              # the bag holds the run from sample 0
    with Node("replay_probe", domain_id=domain_id, install_signal_handlers=False) as probe:
        answers, dup = {}, []

        def on_cmd(m):
            k = stamp_to_ns(m.header.stamp)
            (dup.append(k) if k in answers else None)
            answers[k] = list(m.torque)
        probe.create_subscription("force_graph_msgs/msg/JointTorqueCommand", "/joint_torque_command", on_cmd,
                                  qos.COMMANDS)
        diag = []
        probe.create_subscription("diagnostic_msgs/msg/DiagnosticArray", "/diagnostics", lambda m: diag.append(
            {kv.key: kv.value for st in m.status for kv in st.values}))
        graph.start("opspace_controller", params=force_task.CONTROLLER_PARAMS)
        graph.wait_for_topic("/joint_states", publishers=0, subscribers=1, timeout=60)
        probe.spin(until=lambda: probe.subscriptions[0].publisher_count > 0, timeout=30)
        player = graph.start_command(fgraph_argv("bag", "play", str(bag_dir), "--rate", "2", "--topics", *REPLAYED,
                                                 "--wait-for-subscribers", "20", "--delay", "1", "--clock", "100"),
                                     "player")
        n = len(recorded)
        probe.spin(until=lambda: len(answers) >= n or not player.alive, timeout=240)
        assert graph.wait_for_exit(player, 60) == 0, player.output()
        while len(answers) < n:                      # the controller may still work through its backlog
            seen = len(answers)
            probe.spin(until=lambda: len(answers) > seen, timeout=30)
            if len(answers) == seen:
                break                                # no progress for 30 s: what is missing stays missing
    assert not dup, f"{len(dup)} samples answered twice"
    missing = sorted(set(recorded) - set(answers))
    assert not missing and set(answers) <= set(recorded), (len(answers), len(recorded), missing[:3], missing[-3:],
                                                           diag[-1:])
    differ = sorted(t for t in recorded if answers[t] != recorded[t])
    assert not differ, f"{len(differ)} of {n} commands differ, first at t = {differ[0] * 1e-9:.4f} s"


def test_fgraph_up_brings_the_graph_up_and_stops_only_its_own(domain_id, tmp_path):
    env = dds_config.child_env(domain_id)
    proc = subprocess.Popen(fgraph_argv("up", "--mode", "lockstep", "--duration", "6"), env=env, text=True,
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
    try:
        out, _ = proc.communicate(timeout=180)
    finally:
        if proc.poll() is None:
            proc.send_signal(signal.SIGINT)
            proc.wait(30)
    assert proc.returncode == 0, out
    for name in ("sim_plant", "force_sensor_driver", "torque_servo", "dynamics_coefficients", "opspace_controller"):
        assert f"started {name}" in out
    assert "graph up on domain" in out and "phase free" in out, out[-2000:]
    assert "stopped; ran" in out


def test_fgraph_up_refuses_a_bad_config_in_one_line(domain_id, tmp_path):
    bad = tmp_path / "graph.yaml"
    bad.write_text("no_such_node:\n  ros__parameters:\n    rate: 1.0\n")
    out = subprocess.run(fgraph_argv("up", "--config", str(bad)), env=dds_config.child_env(domain_id), text=True,
                         capture_output=True, timeout=60)
    assert out.returncode == 2 and out.stderr.count("\n") == 1 and "no_such_node" in out.stderr, out.stderr


NODES = ("/sim_plant", "/torque_servo", "/opspace_controller", "/dynamics_coefficients", "/force_sensor_driver")


def _realtime_run(domain_id, warm_up_steps=1000, steps=2500):
    """``fgraph up`` in realtime, nobody commanding: the nodes' /diagnostics after ``warm_up_steps``
    plant periods and ``steps`` periods later, the tool positions in between and the plant's (steps,
    deadline misses) at each of its /diagnostics (1 s) in between; None for the figures where the
    machine refused SCHED_FIFO (checked to be reported)."""
    up = subprocess.Popen(fgraph_argv("up", "--duration", "30"), env=dds_config.child_env(domain_id),
                          text=True, stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
    try:
        with Node("probe", domain_id=domain_id, install_signal_handlers=False) as probe:
            diag, poses, plant = {}, [], []

            def on_diag(m):
                diag.update({s.name: {kv.key: kv.value for kv in s.values} for s in m.status})
                if any(s.name == "/sim_plant" for s in m.status):
                    plant.append((int(diag["/sim_plant"]["steps"]), int(diag["/sim_plant"]["late_command_periods"])))
            probe.create_subscription("diagnostic_msgs/msg/DiagnosticArray", "/diagnostics", on_diag)
            probe.create_subscription("force_graph_msgs/msg/OpspaceState", "/opspace/state", lambda m: poses.append(
                (m.pose.position.x, m.pose.position.y, m.pose.position.z)), qos.DEFAULT.replace(depth=1000))
            n = lambda: int(diag.get("/sim_plant", {}).get("steps", 0))
            probe.spin(until=lambda: n() >= warm_up_steps, timeout=60)
            a, n0, p0 = {k: dict(v) for k, v in diag.items()}, len(poses), len(plant) - 1
            probe.spin(until=lambda: n() >= int(a["/sim_plant"]["steps"]) + steps, timeout=30)
            b, window, seconds = {k: dict(v) for k, v in diag.items()}, poses[n0:], plant[p0:]
    finally:
        up.send_signal(signal.SIGINT)
        out = up.communicate(timeout=60)[0]
    assert up.returncode == 0, out
    sched = {node: b[node]["scheduling"] for node in NODES}
    if all(v.startswith("SCHED_FIFO") for v in sched.values()):
        return a, b, window, seconds
    assert all("refused" in v for v in sched.values()), sched
    assert out.count("realtime_priority") >= len(NODES) and "warning:" in out, out
    warnings.warn(f"SCHED_FIFO refused on this machine ({sched['/sim_plant']}): reported as it must be; "
                  "the realtime figures need it and are not asserted here")
    return None


def _misses(a, b) -> tuple[int, int]:
    d = lambda key: int(b["/sim_plant"][key]) - int(a["/sim_plant"][key])
    return d("late_command_periods"), d("steps")


def test_realtime_graph_comes_up_steps_and_reports_its_deadline_misses(domain_id):
    """``fgraph up`` in realtime, in the default run: every node reports how it is scheduled, the plant
    steps on the system clock and counts the periods stepped without the servo's answer.  Whether
    the loop holds (the misses below 1 %) depends on the machine: the timing test below."""
    run = _realtime_run(domain_id, warm_up_steps=500, steps=500)
    if run is None:
        return
    a, b, _window, seconds = run
    late, steps = _misses(a, b)
    assert steps >= 500 and 0 <= late <= steps and len(seconds) >= 1, (late, steps)
    assert b["/sim_plant"]["mode"] == "realtime" and float(b["/sim_plant"]["real_time_factor"]) > 0.5, b["/sim_plant"]


@pytest.mark.timing      # wall-clock, machine-dependent: where wake-ups cost 2x (an EPYC VM, 2026-12) it misses 98 %
def test_realtime_graph_holds_its_rates_and_the_arm(domain_id):
    """Issue 16 item 4: ``fgraph up`` in realtime on this machine, after 4 s of warm-up, over 10 s of
    plant time: under 1 % of the torque loop's periods are stepped without the servo's answer to
    their own state (deadline misses; the normal scheduler misses 60 % and the arm falls) in the
    median second, under 2 % over the 10 s; every node keeps its rate, the plant keeps wall time,
    hardly a period goes to 0 V or trips the servo's watchdog, and with nobody commanding the tool
    stays within 5 mm.  The median second, because the host stalls even an idle machine's FIFO
    threads now and then (``bench/host_stalls.py``: a 2 ms cyclic thread at priority 70, alone, woke
    > 2 ms late 2-3 times in 20 s, once 4.7 ms) and one stall is a burst of misses in one second; a
    graph that misses steadily fails both.  The
    loop needs SCHED_FIFO (``realtime_priority``); where the machine refuses it, each node and
    ``fgraph up`` must say so."""
    run = _realtime_run(domain_id, warm_up_steps=2000, steps=5000)
    if run is None:
        return
    a, b, window, seconds = run
    late, steps = _misses(a, b)
    d = lambda key: int(b["/sim_plant"][key]) - int(a["/sim_plant"][key])
    per_second = sorted((m1 - m0) / (s1 - s0) for (s0, m0), (s1, m1) in zip(seconds, seconds[1:]) if s1 > s0)
    assert len(per_second) >= 8 and per_second[len(per_second) // 2] < 0.01, (per_second, late, steps)
    assert steps >= 5000 and late < 0.02 * steps, (late, steps, per_second, b["/sim_plant"])
    assert d("stale_command_periods") <= 0.01 * steps and d("dropped_periods") == 0, b["/sim_plant"]
    assert float(b["/sim_plant"]["real_time_factor"]) > 0.98, b["/sim_plant"]
    for node, hz, tol in (("/torque_servo", 500, 0.02), ("/opspace_controller", 200, 0.05),
                          ("/dynamics_coefficients", 100, 0.1)):
        assert abs(float(b[node]["rate_achieved_hz"]) - hz) < tol * hz, (node, b[node])
    trips = int(b["/torque_servo"]["watchdog_trips"]) - int(a["/torque_servo"]["watchdog_trips"])
    assert trips <= 2, b["/torque_servo"]          # a 200 Hz command 15 ms late: a brief safe hold
    drift = max(math.dist(p, window[0]) for p in window)
    assert len(window) > 1000 and drift < 5e-3, (len(window), drift)
