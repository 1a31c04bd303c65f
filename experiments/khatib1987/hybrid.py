"""A hybrid motion / force task for the inner-loop and two-level-rate comparisons (Khatib 1987 eq. (47)).

Tool pressed on the 1e4 N/m surface with -10 N along base z (force-controlled) while x follows a
2 cm, 1 Hz sine (motion-controlled), in process on sim_plant's flexible PUMA (lockstep timing).
Force error: RMS of f - f_d [N] after settling; tracking error: RMS of x - x_d [m].
"""
from __future__ import annotations

import numpy as np

from experiments.khatib1987.graph_run import Q_PRESS

AMP, FREQ, F_D, T_SETTLE = 0.02, 1.0, -10.0, 0.5


def run_case(inner_loop: bool = True, servo_rate: float = 200.0, coeff_rate: float = 100.0, duration: float = 2.0,
             period: float | None = None) -> dict:
    from experiments.khatib1987.inprocess import run
    from opspace_controller.coeff_msg import make_dynamics
    from opspace_controller.servo import ServoConfig
    import pinocchio as pin
    period = period or (0.001 if servo_rate > 500 else 0.002)
    dyn = make_dynamics("puma560", "tool0", [0, 1, 2], 0.02)
    pin.framesForwardKinematics(dyn.model, dyn.data, Q_PRESS)
    p0 = dyn.data.oMf[dyn.frame_id].translation.copy()

    def goal(t):
        if t < T_SETTLE:
            return None
        w, g, v, a = 2 * np.pi * FREQ, p0.copy(), np.zeros(3), np.zeros(3)
        g[0] += AMP * np.sin(w * (t - T_SETTLE))
        v[0], a[0] = AMP * w * np.cos(w * (t - T_SETTLE)), -AMP * w * w * np.sin(w * (t - T_SETTLE))
        return g, v, a                                  # x_d, xd_d, xdd_d of eq. (31)
    r = run(lambda t: F_D, duration, servo_rate=servo_rate, coeff_rate=coeff_rate, inner_loop=inner_loop,
            q0=Q_PRESS, cfg=ServoConfig(blend_time=0.0, v_max=0.0), goal_of_t=goal, period=period,
            force_delay=int(round(0.004 / period)),
            progress_desc=f"hybrid task {servo_rate:g}/{coeff_rate:g} Hz" + ("" if inner_loop else ", open loop"))
    m = r.t >= T_SETTLE + 0.25
    x_d = p0[0] + AMP * np.sin(2 * np.pi * FREQ * (r.t - T_SETTLE))
    return {"inner_loop": inner_loop, "servo_rate_hz": servo_rate, "coefficient_rate_hz": coeff_rate,
            "plant_period_s": period, "force_rms_error_n": float(np.sqrt(np.mean((r.f_meas[m] - F_D) ** 2))),
            "force_max_error_n": float(np.abs(r.f_meas[m] - F_D).max()),
            "tracking_rms_error_m": float(np.sqrt(np.mean((r.x[m, 0] - x_d[m]) ** 2))),
            "contact_kept": bool(r.contact_plant[r.t_plant >= T_SETTLE].all()), "trace": r}
