"""opspace_controller's memory is flat (issue 17 item 7): the node, built in-process on a test-unique
domain, is driven through its own callbacks for 10 000 plant samples (1 kHz stamps: joint_states, a
wrench per sample, coefficients every 10 ms) in realtime (its timer callback after each sample) and
lockstep (one command per sample), publishing every command and state over DDS.

Before the fix its native heap grew 240 B per servo period (eigenpy's Quaternion(R) on C-order
matrices, see test/unit/opspace_controller/test_memory.py): 2.4 MB per 10 000 periods; bench/soak.py
measured 2.8 MB/min in realtime at 200 Hz.  Bounds: native heap (glibc mallinfo2, exact) and live Python
memory blocks per 10 000 samples, after a warm-up that fills the bounded buffers (512 wrenches,
8 coefficient sets, 1000 commands of writer history)."""
import gc
import sys

import numpy as np
import pytest

from force_graph import msgs
from force_graph.clock import ns_to_stamp
from force_graph.diagnostics import heap_in_use_bytes
from opspace_controller.coeff_msg import fill_msg, make_dynamics
from opspace_controller.node import OpspaceControllerNode
from robot_models import PUMA560_QN

SAMPLES = 10_000
WARMUP = 2_000
NATIVE_BOUND = 64 * 1024
"""Native heap growth allowed per 10 000 samples [B] (unfixed: 240 B per servo period)."""
PYTHON_BOUND = 1_000
"""Growth of the live Python memory blocks (``sys.getallocatedblocks``) allowed per 10 000 samples
(measured: about +100, caches; one small tuple kept per sample: +10 000)."""


class _Driver:
    """Feeds the node's callbacks as the graph would (plant samples t_k = k ms)."""

    def __init__(self, node):
        self.node, self.k = node, 0
        self.js, self.ws = msgs.get("sensor_msgs/msg/JointState"), msgs.get("geometry_msgs/msg/WrenchStamped")
        dc = msgs.get("force_graph_msgs/msg/DynamicsCoefficients")
        self.q0 = np.asarray(PUMA560_QN, dtype=float)
        dyn = make_dynamics("puma560", "tool0", (0, 1, 2, 3, 4, 5), 0.01)
        self.coeffs = dc()
        fill_msg(self.coeffs, dyn(self.q0, np.zeros(6)), node.names, "tool0", (0, 1, 2, 3, 4, 5), 0.01, 1e-3)

    def run(self, n: int) -> None:
        node, realtime = self.node, self.node.p.mode == "realtime"
        for _ in range(n):
            k = self.k = self.k + 1
            s = k * 1_000_000
            if k % 10 == 0:
                ns_to_stamp(s, self.coeffs.header.stamp)
                node.inputs.on_coefficients(self.coeffs)
            w = self.ws()
            w.header.frame_id, w.wrench.force.z = "ft_sensor", 3.0
            ns_to_stamp(s, w.header.stamp)
            node.inputs.on_wrench(w)
            js = self.js(name=list(node.names), position=(self.q0 + 1e-3 * np.sin(1e-3 * k)).tolist())
            ns_to_stamp(s, js.header.stamp)
            node._on_states(js)
            if realtime:
                node.loop.tick()


@pytest.fixture(params=["realtime", "lockstep"])
def driven(request, domain_id):
    node = OpspaceControllerNode(["--ros-args", "-p", f"mode:={request.param}", "-p", "force_axes:=[2]",
                                  "-p", "lockstep_wrench_from:=0.0"])
    try:
        d = _Driver(node)
        d.run(WARMUP)
        yield d
    finally:
        node.destroy()


@pytest.mark.skipif(heap_in_use_bytes() is None, reason="glibc mallinfo2 not available")
def test_memory_flat_over_10k_samples(driven):
    node = driven.node
    c = node.diagnostics.counters
    steps0, holds0, sent0 = c["servo_steps"], c["holds"], node.out.pub.published
    gc.collect()
    h0, b0 = heap_in_use_bytes(), sys.getallocatedblocks()
    driven.run(SAMPLES)
    gc.collect()
    grown, blocks = heap_in_use_bytes() - h0, sys.getallocatedblocks() - b0
    steps = c["servo_steps"] - steps0
    assert node.out.pub.published - sent0 == (SAMPLES if node.p.mode == "lockstep" else steps)
    assert steps >= SAMPLES // 5 and c["holds"] == holds0                    # the law ran, no hold
    assert not any(v for k, v in c.items() if k.startswith("rejected_"))
    assert grown < NATIVE_BOUND, f"native heap grew {grown} B in {SAMPLES} samples ({steps} servo periods)"
    assert blocks < PYTHON_BOUND, (f"{blocks} more Python objects after {SAMPLES} samples (find them with "
                                   "tracemalloc snapshots compared by traceback)")
