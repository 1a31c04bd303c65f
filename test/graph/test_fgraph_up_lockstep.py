"""Issue 34: ``fgraph up --mode lockstep`` as a user runs it -- the whole graph on the paper preset,
nothing but the command line -- keeps stepping, and a force typed with ``fgraph topic pub`` presses
the tool on the plane with the commanded force (ground truth: /sim/contact).

At a7a54f0 the paper preset's 3-of-4 force-sensor decimation left the newest wrench up to 6.3 ms old
at a plant sample while opspace_controller waited for one younger than its 6 ms default: every few
samples the graph stood for the 10 s wait (real-time factor 0.03, no contact force).  Measured here:
real-time factor 0.24-0.25 on a quiet machine; the bound below is what separates a stepping graph
from a stalling one with room for a loaded machine (a wall-clock figure, but one a stall misses 8x)."""
import signal
import subprocess
import threading
import time

import numpy as np
import pytest

from force_graph import dds_config, qos
from force_graph.clock import stamp_to_ns
from force_graph.launch import fgraph_argv
from force_graph.node import Node

MIN_RTF = 0.1
"""Plant seconds per wall second the lockstep graph keeps at least (stalled at a7a54f0: 0.03)."""


def _pub(domain_id: int, header: str) -> str:
    out = subprocess.run(fgraph_argv("topic", "pub", "-1", "/opspace/force_command", "geometry_msgs/msg/WrenchStamped",
                                     "{header: %s, wrench: {force: {z: -10.0}}}" % header, "-w", "1"),
                         env=dds_config.child_env(domain_id), text=True, capture_output=True, timeout=60)
    assert out.returncode == 0, out.stdout + out.stderr
    return out.stdout


@pytest.mark.parametrize("header", ["{frame_id: base_link}", "auto"], ids=["stamp0", "header_auto"])
def test_lockstep_graph_steps_and_presses_with_a_hand_typed_force(domain_id, header):
    up = subprocess.Popen(fgraph_argv("up", "--mode", "lockstep", "--duration", "120"),
                          env=dds_config.child_env(domain_id), text=True,
                          stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
    shown: list[str] = []
    threading.Thread(target=lambda: shown.extend(up.stdout), daemon=True).start()     # its terminal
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
            out = _pub(domain_id, header)
            if header == "auto":                       # stamped on the graph's clock, not the wall clock
                assert "stamping with the graph's /clock" in out, out
            t_pub = clock[0]
            probe.spin(until=lambda: clock[0] >= t_pub + int(2.7e9), timeout=60)
            rtf = (clock[0] - c0) * 1e-9 / (time.monotonic() - w0)
            waits = {n: d.get("waiting_for") for n, d in diag.items() if d.get("waiting_for")}
            assert clock[0] >= t_pub + int(2.7e9) and clock[0] >= int(3e9), (clock[0], waits)
            assert rtf >= MIN_RTF, (rtf, waits)
            last = [f for t, f in contact if t >= clock[0] - int(1e9)]
            # a command the graph refuses is said on fgraph up's terminal, by the node that refused it
            _pub(domain_id, "{frame_id: world_link}")
            probe.spin(until=lambda: any("[opspace_controller]" in x and "world_link" in x for x in shown), timeout=20)
    finally:
        up.send_signal(signal.SIGINT)
        up.wait(60)
    log = "".join(shown)
    assert up.returncode == 0, log[-3000:]
    assert any(x.startswith("[opspace_controller] [WARN]") and "world_link" in x for x in shown), log[-3000:]
    assert len(last) > 100 and abs(np.mean(last) - 10.0) < 1.0, (len(last), np.mean(last) if last else None)
    assert np.min(last) > 8.0 and np.max(last) < 12.0, (np.min(last), np.max(last))
