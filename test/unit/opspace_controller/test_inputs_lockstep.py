"""Input checks (joint vectors by name, wrench frames) and the lockstep bookkeeping."""
import numpy as np
import pinocchio as pin

from opspace_controller.inputs import pose_from_msg, wrench_to_base
from force_graph.lockstep import Grid
from opspace_controller.lockstep import WrenchBuffer


def test_wrench_frames_to_base_about_the_tip():
    R = pin.exp3(np.array([0.3, -0.2, 0.5]))
    p_s = np.array([0.5, 0.1, 0.4])
    p_t = p_s + 0.1 * R[:, 2]
    f_b = np.array([1.0, -2.0, 3.0])                    # a pure force at the tip, base axes
    # as the sensor sees it: force in sensor axes, moment about the sensor origin
    f_s = R.T @ f_b
    t_s = R.T @ np.cross(p_t - p_s, f_b)
    for frame, w in (("ft_sensor", np.r_[f_s, t_s]), ("tool0", np.r_[f_s, 0, 0, 0]),
                     ("base_link", np.r_[f_b, np.cross(p_t, f_b)]), ("", np.r_[f_b, np.cross(p_t, f_b)])):
        bad, out = wrench_to_base(frame, w, R, p_s, p_t, R)
        assert bad is None
        np.testing.assert_allclose(out, np.r_[f_b, 0, 0, 0], atol=1e-12, err_msg=frame)
    assert wrench_to_base("world2", np.zeros(6), R, p_s, p_t, R)[0] == "frame"
    assert wrench_to_base("tool0", np.full(6, np.nan), R, p_s, p_t, R)[0] == "nonfinite"


def test_pose_checks():
    class P:  # geometry_msgs/Pose stand-in with the fields used
        class position:
            x, y, z = 0.1, 0.2, 0.3

        class orientation:
            x, y, z, w = 0.0, 0.0, 0.0, 1.0
    assert pose_from_msg(P, "base_link")[0] is None
    assert pose_from_msg(P, "tool0")[0] == "frame"
    P.orientation.w = 0.5
    assert pose_from_msg(P, "")[0] == "quaternion"


def test_grid_crossings_and_wrench_pick():
    g = Grid(5_000_000)                                 # 200 Hz on 2 ms samples
    due = [k for k in range(12) if g.due(k * 2_000_000)]
    assert due == [0, 3, 5, 8, 10]                      # 0, 6, 10, 16, 20 ms: one per 5 ms grid cell
    w = WrenchBuffer()
    for s in (1_000_000, 3_400_000, 5_800_000):
        assert w.add(s, s)
    assert not w.add(2_000_000, 0)                      # out of order refused
    assert not w.ready(10_000_000, 4_000_000)           # nothing acquired after 6 ms yet
    assert w.ready(9_000_000, 4_000_000)
    assert w.pick(9_000_000, 4_000_000)[0] == 3_400_000


def test_lockstep_inputs_far_ahead_of_the_steps_are_all_kept_until_passed():
    """A replay's player may publish coefficients and wrenches seconds ahead of a loaded controller's
    steps: each step still gets the coefficients of its own grid point and its own wrench pick (a
    count-bounded buffer had dropped them, and the replayed commands differed); what steps passed goes."""
    from opspace_controller.servo_inputs import ServoInputs
    ms = 1_000_000
    inp = ServoInputs(True, 4 * ms, 0, (6, 6, {}), refuse=None, arrived=lambda: None)
    for k in range(300):                                  # 3 s of 100 Hz coefficients, 2.4 ms wrenches
        inp.add_coefficients(k * 10 * ms, f"c{k}")
    for k in range(1250):
        inp.wrenches.add(k * 2_400_000, k)
    for s in range(10 * ms, 2_990 * ms, 10 * ms):         # then the steps, each at a grid point
        assert inp.coefficients(s) == (s, f"c{s // (10 * ms)}")
        assert inp.wrench(s)[0] == (s - 4 * ms) // 2_400_000 * 2_400_000       # the latest <= t - D
    assert len(inp.coeffs) <= 2 and len(inp.wrenches.stamps) <= 1250 - 1240      # the passed ones dropped
    assert inp.coefficients(5 * ms)[0] == 2_990 * ms      # a grid point dropped or never sent: the latest
    realtime = ServoInputs(False, 0, 0, (6, 6, {}), refuse=None, arrived=lambda: None)
    for k in range(100):
        realtime.add_coefficients(k, k)
    assert realtime.coefficients(None) == (99, 99) and len(realtime.coeffs) == 8
