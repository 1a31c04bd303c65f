"""Issue 34: ``fgraph up --mode lockstep`` as a user runs it -- the whole graph on the paper preset,
nothing but the command line -- keeps stepping, and a force typed with ``fgraph topic pub`` presses
the tool on the plane with the commanded force (ground truth: /sim/contact).

At a7a54f0 the paper preset's 3-of-4 force-sensor decimation left the newest wrench up to 6.3 ms old
at a plant sample while opspace_controller waited for one younger than its 6 ms default: every few
samples the graph stood for the 10 s wait (real-time factor 0.03, no contact force), and
opspace_controller counted each wait it gave up as ``lockstep_wait_timeouts``.  The test asserts that
no node of the graph gave up a lockstep wait: a stall shows there however loaded the machine is (the
real-time factor, 0.24-0.25 on a quiet machine, is only reported)."""
import signal
import subprocess
import threading
import time

import numpy as np

from force_graph import dds_config, qos
from force_graph.clock import stamp_to_ns
from force_graph.launch import fgraph_argv
from force_graph.node import Node

TIMEOUT_COUNTERS = ("lockstep_wait_timeouts", "lockstep_timeouts")
"""Diagnostics counters of a lockstep wait given up (opspace, torque_servo; sim_plant)."""


def _pub(domain_id: int, header: str, fz: float = -10.0) -> str:
    out = subprocess.run(fgraph_argv("topic", "pub", "-1", "/opspace/force_command", "geometry_msgs/msg/WrenchStamped",
                                     "{header: %s, wrench: {force: {z: %g}}}" % (header, fz), "-w", "1"),
                         env=dds_config.child_env(domain_id), text=True, capture_output=True, timeout=60)
    assert out.returncode == 0, out.stdout + out.stderr
    return out.stdout


def test_lockstep_graph_steps_and_presses_with_hand_typed_forces(domain_id, record_property):
    """One graph run: -10 N typed with stamp 0 (the tool 2 cm above the plane: it travels, touches,
    settles; 3.5 s of plant time), then -15 N with ``header: auto`` (stamped with the graph's /clock;
    3 s), each judged over its last second of ground truth; then a force in
    an unknown frame, which opspace_controller refuses and ``fgraph up`` shows on its terminal."""
    up = subprocess.Popen(fgraph_argv("up", "--mode", "lockstep", "--duration", "120"),
                          env=dds_config.child_env(domain_id), text=True,
                          stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
    shown: list[str] = []
    threading.Thread(target=lambda: shown.extend(up.stdout), daemon=True).start()     # its terminal
    pressed = {}
    try:
        with Node("probe", domain_id=domain_id, install_signal_handlers=False) as probe:
            clock, contact, diag = [0], [], {}
            probe.create_subscription("rosgraph_msgs/msg/Clock", "/clock",
                                      lambda m: clock.__setitem__(0, stamp_to_ns(m.clock)), qos.CLOCK)
            probe.create_subscription("force_graph_msgs/msg/ContactState", "/sim/contact", lambda m: contact.append(
                (stamp_to_ns(m.header.stamp), m.normal_force)), qos.DEFAULT.replace(depth=1000))
            probe.create_subscription("diagnostic_msgs/msg/DiagnosticArray", "/diagnostics", lambda m: diag.update(
                {s.name: {kv.key: kv.value for kv in s.values} for s in m.status}))
            probe.spin(until=lambda: clock[0] >= int(0.3e9), timeout=90)
            assert clock[0] >= int(0.3e9), f"the graph never reached 0.3 s of plant time; diagnostics {diag}"
            w0, c0 = time.monotonic(), clock[0]
            for header, fz, hold in (("{frame_id: base_link}", -10.0, 3.5), ("auto", -15.0, 3.0)):
                out = _pub(domain_id, header, fz)
                if header == "auto":                   # stamped on the graph's clock, not the wall clock
                    assert "stamping with the graph's /clock" in out, out
                probe.spin(timeout=0.1)                # the clock as it is now, after the publish
                t_pub = clock[0]
                probe.spin(until=lambda: clock[0] >= t_pub + int(hold * 1e9), timeout=60)
                waits = {n: d.get("waiting_for") for n, d in diag.items() if d.get("waiting_for")}
                assert clock[0] >= t_pub + int(hold * 1e9), (clock[0], waits)
                pressed[fz] = [f for t, f in contact if t >= clock[0] - int(1e9)]
            record_property("real_time_factor", (clock[0] - c0) * 1e-9 / (time.monotonic() - w0))
            probe.spin(until=lambda: sum(any(k in d for k in TIMEOUT_COUNTERS) for d in diag.values()) >= 3,
                       timeout=10)
            gave_up = {n: {k: d[k] for k in TIMEOUT_COUNTERS if k in d} for n, d in diag.items()
                       if any(k in d for k in TIMEOUT_COUNTERS)}
            assert len(gave_up) >= 3 and not any(int(v) for c in gave_up.values() for v in c.values()), gave_up
            # a command the graph refuses is said on fgraph up's terminal, by the node that refused it
            _pub(domain_id, "{frame_id: world_link}")
            probe.spin(until=lambda: any("[opspace_controller]" in x and "world_link" in x for x in shown), timeout=20)
    finally:
        up.send_signal(signal.SIGINT)
        up.wait(60)
    log = "".join(shown)
    assert up.returncode == 0, log[-3000:]
    assert any(x.startswith("[opspace_controller] [WARN]") and "world_link" in x for x in shown), log[-3000:]
    for fz, last in pressed.items():
        assert len(last) > 100 and abs(np.mean(last) + fz) < 1.0, (fz, len(last), np.mean(last) if last else None)
        # the press holds: no contact loss, no excursion past 3 N (when the typed force lands hangs on the
        # wall clock; one loaded run dipped 2.1 N below 15 N, the paper preset's force noise is ~1 N rms)
        assert abs(np.min(last) + fz) < 3.0 and abs(np.max(last) + fz) < 3.0, (fz, np.min(last), np.max(last))
