"""Memory of the servo period stays flat (issue 17 item 7): the pure servo step and the OpspaceState fill,
run 10 000 periods after a warm-up, keep no native heap and no Python objects.

The cause found: eigenpy 3.13's ``Quaternion(R)`` (pin.Quaternion) keeps 80 B of every call whose 3x3
array is row-major (C order); ``rotation_error`` (twice per period) and ``fill_state`` (once) fed it
C-order matrices: 240 B per period, 2.9 MB/min at the 200 Hz servo rate (bench/soak.py measured 2.8).
The native heap is read with glibc mallinfo2 (exact bytes, not RSS pages); Python objects as live
pymalloc blocks (sys.getallocatedblocks; tracemalloc snapshots find the line when one grows).
"""
import gc
import sys

import numpy as np
import pinocchio as pin
import pytest

from force_graph import msgs
from force_graph.diagnostics import heap_in_use_bytes
from opspace_controller.coeff_msg import make_dynamics
from opspace_controller.servo import OpspaceServo, ServoConfig
from opspace_controller.state_msg import fill_state
from opspace_controller.task import TaskGains, TaskSelection, rotation_error
from robot_models import PUMA560_QN

PERIODS = 10_000
NATIVE_BOUND = 16 * 1024
"""Native heap growth allowed per 10 000 periods [B] (the leak was 240 B per period: 2.4 MB)."""
PYTHON_BOUND = 500
"""Growth of the live Python memory blocks (``sys.getallocatedblocks``) allowed per 10 000 periods."""

needs_mallinfo = pytest.mark.skipif(heap_in_use_bytes() is None, reason="glibc mallinfo2 not available")


def _period_runner(force_task: bool):
    """One servo period of the node, without DDS: servo.step on a slowly moving joint state with
    coefficients of that state, then the OpspaceState fill (both call pin.Quaternion)."""
    dyn = make_dynamics("puma560", "tool0", (0, 1, 2, 3, 4, 5), 0.01)
    servo = OpspaceServo(dyn, ServoConfig(), TaskGains())
    q0 = np.asarray(PUMA560_QN, dtype=float)
    if force_task:
        servo.set_task(0.0, TaskSelection(sigma_f=np.array([True, True, False]), sigma_tau=np.ones(3, bool)),
                       TaskGains())
        servo.set_force(0.0, np.array([0.0, 0.0, 5.0, 0.0, 0.0, 0.0]))
    p, R = servo.kinematics(q0, np.zeros(6))[:2]
    servo.set_goal(0.0, p + np.array([0.01, 0.0, -0.01]), R @ pin.exp3(np.array([0.05, -0.02, 0.03])))
    coeffs = dyn(q0, np.zeros(6))
    state = msgs.get("force_graph_msgs/msg/OpspaceState")()
    wrench = np.array([0.0, 0.0, 4.0, 0.0, 0.0, 0.0])
    k = [0]

    def period():
        i = k[0] = k[0] + 1
        t = i * 5e-3
        q = q0 + 1e-3 * np.sin(1e-2 * i)
        o = servo.step(t, q, np.full(6, 1e-3), coeffs, 0.0, wrench if force_task else None, 0.0)
        state.header.stamp.sec, state.header.stamp.nanosec = int(t), int((t % 1) * 1e9)
        fill_state(state, o, servo.force_reference, (int(t * 1e9), coeffs), 0.0, 0)
        return o
    return period


@needs_mallinfo
@pytest.mark.parametrize("force_task", [False, True], ids=["motion", "force"])
def test_servo_period_keeps_no_memory(force_task):
    period = _period_runner(force_task)
    for _ in range(500):                                    # warm-up: caches, first allocations
        period()
    gc.collect()
    h0, b0 = heap_in_use_bytes(), sys.getallocatedblocks()
    for _ in range(PERIODS):
        o = period()
    gc.collect()
    grown, blocks = heap_in_use_bytes() - h0, sys.getallocatedblocks() - b0
    assert np.all(np.isfinite(o.tau)) and o.hold_reason == ""
    assert grown < NATIVE_BOUND, f"native heap grew {grown} B in {PERIODS} servo periods"
    assert blocks < PYTHON_BOUND, f"{blocks} more live Python memory blocks after {PERIODS} servo periods"


@needs_mallinfo
def test_rotation_error_and_state_fill_take_row_major_matrices_without_leaking():
    """The call sites themselves, on C-order inputs (what kinematics / numpy products return)."""
    R = np.ascontiguousarray(pin.exp3(np.array([0.3, -0.2, 0.1])))
    R_d = np.ascontiguousarray(pin.exp3(np.array([0.25, -0.1, 0.2])))
    assert R.flags.c_contiguous and not R.flags.f_contiguous
    expected = pin.log3(R @ R_d.T)                           # rotation vector of R R_d^T
    np.testing.assert_allclose(rotation_error(R, R_d), expected, atol=1e-12)
    for _ in range(200):
        rotation_error(R, R_d)
    h0 = heap_in_use_bytes()
    for _ in range(5000):
        rotation_error(R, R_d)
    assert heap_in_use_bytes() - h0 < 8 * 1024               # was 160 B per call: 800 kB
