"""The torque loop for fault tests: sim_plant (Pfeffer's joint-3 rig, link free) + torque_servo +
square-wave commander + ``fgraph bag record``, as separate processes on the test's domain, and a
probe that keeps every ActuatorCommand / JointTorqueCommand it receives and the /diagnostics.

Plain helper module (not a test): ``from torque_loop_rig import TorqueLoop``.
"""
from __future__ import annotations

import re
import signal
from pathlib import Path

from force_graph_bringup.commanders import commander_argv
from force_graph import bag
from force_graph.clock import stamp_to_ns
from force_graph.fault_inject import DiagnosticsWatch
from force_graph.launch import fgraph_argv

PERIOD = 0.002                       # control period T [s]
PERIOD_NS = 2_000_000
COMMAND_TIMEOUT = 3.0                # torque_servo command_timeout [periods] (its default)
RAMP_TIME = 0.05                     # torque_servo ramp_time [s] (its default)
RECORDED = ["/actuator_command", "/joint_torque_command", "/joint_states"]


class TorqueLoop:
    def __init__(self, graph, probe, bag_dir: Path, mode: str, servo: dict | None = None,
                 plant: dict | None = None, watch_commands: bool = True):
        self.g, self.probe, self.bag_dir, self.mode = graph, probe, bag_dir, mode
        self.diag = DiagnosticsWatch(probe)
        self.act: list[tuple[int, tuple]] = []           # (stamp ns, voltages) in arrival order
        self.cmd: list[int] = []                         # JointTorqueCommand stamps
        probe.create_subscription("force_graph_msgs/msg/ActuatorCommand", "/actuator_command",
                                  lambda m: self.act.append((stamp_to_ns(m.header.stamp), tuple(m.voltage))))
        self.watch_commands = watch_commands             # False when the test floods that topic
        if watch_commands:
            probe.create_subscription("force_graph_msgs/msg/JointTorqueCommand", "/joint_torque_command",
                                      lambda m: self.cmd.append(stamp_to_ns(m.header.stamp)))
        probe.spin_once(0.0)
        self.rec = graph.start_command(fgraph_argv("bag", "record", "-o", str(bag_dir), "--flush-interval", "0.2",
                                                   *RECORDED), "recorder")
        graph.wait(lambda: any(line.startswith("recording to") for line in self.rec.lines), 30, "recorder start")
        lockstep = {"mode": "lockstep", "lockstep_command_wait": 0.5} if mode == "lockstep" else {"mode": "realtime"}
        self.servo = graph.start("torque_servo", params={**lockstep, "diagnostics_period": 0.1, **(servo or {})})
        self.commander = self.start_commander()
        graph.wait_for_topic("/joint_torque_command", publishers=1, subscribers=2 + watch_commands, timeout=30)
        graph.wait_for_topic("/actuator_command", publishers=1, subscribers=2, timeout=30)
        graph.wait(lambda: all(any(f"'{t}'" in line for line in self.rec.lines) for t in RECORDED[:2]), 30,
                   "the recorder's subscriptions")
        self.plant = graph.start("sim_plant", params={
            "mode": mode, "robot": "rig_free", "control_period": PERIOD, "seed": 0,
            "lockstep_timeout": 0.05, "diagnostics_period": 0.1, **(plant or {})})

    def start_commander(self):
        return self.g.start_command(commander_argv("/", {"control_period": PERIOD}), "commander")

    def spin_until(self, cond, timeout: float, what: str) -> None:
        self.probe.spin(until=cond, timeout=timeout)
        assert cond(), f"timed out after {timeout} s waiting for {what}\n" + "\n".join(self.g.lines[-30:])

    def wait_running(self, n: int = 100) -> None:
        """Until n ActuatorCommands with non-zero volts have arrived (the loop is driving the rig)."""
        self.spin_until(lambda: sum(1 for _, u in self.act if any(u)) >= n, 60, f"{n} driven periods")

    def kill(self, proc) -> None:
        proc.signal(signal.SIGKILL)
        proc.popen.wait(10)

    def fresh_diag(self, node: str) -> dict:
        return self.diag.fresh(node)

    def stop_recorder(self) -> dict:
        """SIGINT the recorder; returns its summary (recorded, received, lost) and the bag's stamps."""
        self.rec.stopped = True               # stopped on purpose: its exit is no failure of the graph
        self.rec.signal(signal.SIGINT)
        assert self.rec.popen.wait(30) == 0, self.rec.output()
        self.g.wait(lambda: any(line.startswith("lost messages") for line in self.rec.lines), 10, "summary")
        out = self.rec.output()
        lost = re.search(r"lost messages: (\d+) known \(received (\d+)", out)
        recorded = re.search(r"recorded (\d+) messages", out)
        stamps = {t: [] for t in RECORDED}
        for topic, _t, msg in bag.read(self.bag_dir, RECORDED):
            stamps[topic].append(stamp_to_ns(msg.header.stamp))
        return {"lost": int(lost.group(1)), "received": int(lost.group(2)), "recorded": int(recorded.group(1)),
                "stamps": stamps}

    def assert_recorder_lost_nothing(self) -> dict:
        """The recorder stored every message it received, and every ActuatorCommand / JointTorqueCommand
        the probe received inside the recorded span is in the bag."""
        s = self.stop_recorder()
        assert s["lost"] == 0 and s["recorded"] == s["received"], self.rec.output()
        probe_seen = (("/actuator_command", [t for t, _ in self.act]), ("/joint_torque_command", self.cmd))
        for topic, probe_stamps in probe_seen[:1 + self.watch_commands]:
            in_bag = s["stamps"][topic]
            assert in_bag, topic
            lo, hi = min(in_bag), max(in_bag)
            missing = sorted(set(t for t in probe_stamps if lo <= t <= hi) - set(in_bag))
            assert not missing, f"{topic}: {len(missing)} probe samples not in the bag, first {missing[:5]}"
        return s

