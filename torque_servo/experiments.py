"""Experiments of Pfeffer, Khatib & Hake 1989 Sec. IV against ``sim_plant.rig.SingleJointRig``.

- Fig 9: square-wave torque test, open loop vs closed loop; effective friction defined as the
  smallest square-wave amplitude whose measured torque response reaches ``RESPONSE_FRACTION``
  of the command; 10-90 % rise time, overshoot, steady-state error.
- Fig 10: 1 Hz, 0.1 rad sinusoidal position tracking with a lead/lag outer loop, with and
  without the joint-torque inner loop.
- Rate / delay study: 500 Hz vs 1 kHz (compensators redesigned per rate), 0 vs 0.4 ms delay.

Everything runs in-process and in lockstep: per control period the servo law reads the sensor
sample taken at the end of the previous period, and its command reaches the amplifier after the
computation delay (the previous command is held meanwhile). ``python -m torque_servo.experiments``
writes plots and JSON to docs/experiments/torque_servo/ and prints the metrics tables.
"""
from __future__ import annotations

import json
from dataclasses import asdict, dataclass, replace
from pathlib import Path

import numpy as np
import scipy.signal

from torque_servo.actuator_model import ActuatorParams
from torque_servo.compensator import CompensatorCoeffs, DiscreteCompensator
from torque_servo.design import PAPER_DELAY, discrete_plant, loop_margins
from torque_servo.presets import paper_config, redesigned_config
from torque_servo.servo_law import ServoConfig, TorqueServoLaw

OUT_DIR = Path(__file__).resolve().parent.parent / "docs" / "experiments" / "torque_servo"

RESPONSE_FRACTION = 0.1
"""A square wave "produces a response" when the settled measured torque swing is at least this
fraction of the commanded swing [-] (our measurable definition of the Fig 9(a) threshold)."""

PAPER_FIG9 = {"friction_reduction": 0.97, "rise_s": 0.01, "overshoot": 0.30, "steady_state_error": 0.07,
              "open_loop_threshold_nm": 1.5}
"""Figures quoted in Sec. IV for Fig 9."""

def make_rig(link: str = "free", seed: int = 0):
    """The single-joint rig of sim_plant (imported lazily: pure torque_servo code does not need it)."""
    from sim_plant.rig import SingleJointRig

    return SingleJointRig(link=link, seed=seed)


# --------------------------------------------------------------------------- loop runner
@dataclass
class Trace:
    """Time series of one run, one sample per control period."""

    t: np.ndarray
    """Sample times [s]."""
    tau_cmd: np.ndarray
    """Desired joint torque [N.m]."""
    tau_meas: np.ndarray
    """Sensor-implied torque V_s / g_s [N.m] (what the servo sees)."""
    tau_true: np.ndarray
    """True transmitted torque gamma_3 [N.m]."""
    u: np.ndarray
    """Amplifier command [V]."""
    theta: np.ndarray
    """Encoder link angle theta_m / N [rad]."""
    theta_ref: np.ndarray
    """Position reference [rad] (zeros for torque tests)."""


def _apply(rig, u_prev: float, u: float, period: float, offset: float):
    if offset > 0.0:
        rig.step_control_period(u_prev, offset)
        return rig.step_control_period(u, period - offset)
    return rig.step_control_period(u, period)


def run_torque(rig, tau_cmd: np.ndarray, config: ServoConfig | None, constrained: bool = False,
               open_loop_delay_s: float = 0.0, actuation_offset_s: float | None = None) -> Trace:
    """Drive ``rig`` with desired torques ``tau_cmd`` [N.m], one per period.

    ``config=None`` is the open-loop case of Fig 9(a): U = gamma_d / (N k_m g_a).
    ``actuation_offset_s`` overrides the fractional computation delay the rig applies [s]
    (0 reproduces the graph's lockstep timing, where sim_plant applies U from t_k on).
    """
    p = ActuatorParams()
    period = config.period_s if config else 0.002
    law = TorqueServoLaw(config, 1) if config else None
    offset = law.actuation_offset_s if law else open_loop_delay_s
    if actuation_offset_s is not None:
        offset = actuation_offset_s
    n = tau_cmd.size
    meas, true, us, th = (np.zeros(n) for _ in range(4))
    y, u_prev, w, th_prev = 0.0, 0.0, 0.0, 0.0
    for k in range(n):
        if law:
            u = float(law([tau_cmd[k]], [y], [constrained], motor_velocity=[w])[0])
        else:
            u = float(np.clip(tau_cmd[k] / p.static_volts_to_torque, -10.0, 10.0))
        out = _apply(rig, u_prev, u, period, offset)
        u_prev, y = u, out.torque_measured
        w, th_prev = (out.motor_angle - th_prev) / period, out.motor_angle  # encoder velocity
        meas[k], true[k], us[k], th[k] = y, out.joint_torque, u, out.link_angle
    t = np.arange(n) * period
    return Trace(t, tau_cmd, meas, true, us, th, np.zeros(n))


def square_wave(amplitude: float, half_period_s: float, n_half: int, period_s: float) -> np.ndarray:
    """+A / -A square wave starting at +A, ``n_half`` half periods, sampled every period [N.m]."""
    m = int(round(half_period_s / period_s))
    return amplitude * np.repeat(np.resize([1.0, -1.0], n_half), m)


# --------------------------------------------------------------------------- Fig 9 metrics
@dataclass
class StepMetrics:
    """Square-wave response metrics averaged over the transitions after the first half period."""

    rise_s: float
    """10-90 % rise time of the measured torque [s]."""
    overshoot: float
    """Peak beyond the settled value / step size [-]."""
    steady_state_error: float
    """|settled - A| / A, settled = mean of the last 20 % of each half period [-]."""
    response_ratio: float
    """Settled swing / commanded swing [-]."""
    settling_s: float
    """Time after the transition until the response stays within 10 % of the step of its settled value [s]."""


def step_metrics(y: np.ndarray, amplitude: float, half_period_s: float, period_s: float) -> StepMetrics:
    """Metrics of measured torque ``y`` for a ``square_wave`` of ``amplitude`` [N.m]."""
    m = int(round(half_period_s / period_s))
    n_half = y.size // m
    tail = max(m // 5, 1)
    settled = [y[h * m:(h + 1) * m][-tail:].mean() * (1 if h % 2 == 0 else -1) for h in range(n_half)]
    rises, overs, errs, settles = [], [], [], []
    for h in range(1, n_half):
        sgn = 1.0 if h % 2 == 0 else -1.0
        seg = sgn * y[h * m:(h + 1) * m]
        start, final = -settled[h - 1], settled[h]
        step = final - start
        errs.append(abs(final - amplitude) / amplitude)
        outside = np.flatnonzero(np.abs(seg - final) > 0.1 * abs(step))
        settles.append((outside[-1] + 1) * period_s if outside.size else 0.0)
        if step <= 0:
            rises.append(np.inf)
            overs.append(np.nan)
            continue
        above10 = np.flatnonzero(seg >= start + 0.1 * step)
        above90 = np.flatnonzero(seg >= start + 0.9 * step)
        rises.append((above90[0] - above10[0]) * period_s if above10.size and above90.size else np.inf)
        overs.append(max(seg.max() - final, 0.0) / step)
    ratio = np.mean([(settled[h] + settled[h - 1]) / (2 * amplitude) for h in range(1, n_half)])
    return StepMetrics(float(np.mean(rises)), float(np.nanmean(overs)) if overs else np.nan,
                       float(np.mean(errs)), float(ratio), float(np.mean(settles)))


def response_ratio(y: np.ndarray, amplitude: float, half_period_s: float, period_s: float,
                   min_t: float = 4.0) -> float:
    """Settled swing / commanded swing [-] of a ``square_wave`` response, 0 if not significant.

    Settled windows: the second half of every half period after the first. The swing counts only
    if it exceeds ``min_t`` standard errors of the window means (sensor noise and ADC steps would
    otherwise fake a response at tiny amplitudes).
    """
    m = int(round(half_period_s / period_s))
    n_half = y.size // m
    hi_w = [y[h * m + m // 2:(h + 1) * m] for h in range(1, n_half) if h % 2 == 0]
    lo_w = [y[h * m + m // 2:(h + 1) * m] for h in range(1, n_half) if h % 2 == 1]
    hi, lo = np.concatenate(hi_w), np.concatenate(lo_w)
    swing = hi.mean() - lo.mean()
    se = np.sqrt(hi.var() / hi.size + lo.var() / lo.size)
    return float(swing / (2 * amplitude)) if swing > min_t * se else 0.0


def responds(config: ServoConfig | None, amplitude: float, link: str, half_period_s: float = 0.25,
             n_half: int = 6, seed: int = 0) -> float:
    """Response ratio of a square wave of ``amplitude`` [N.m] (open loop if config is None)."""
    period = config.period_s if config else 0.002
    tr = run_torque(make_rig(link, seed), square_wave(amplitude, half_period_s, n_half, period), config,
                    constrained=(link == "locked"))
    return response_ratio(tr.tau_meas, amplitude, half_period_s, period)


def effective_friction(config: ServoConfig | None, link: str = "free", lo: float = 0.005, hi: float = 8.0,
                       iters: int = 10, **kw) -> float:
    """Smallest square-wave amplitude [N.m] whose response ratio >= RESPONSE_FRACTION (bisection
    on a log scale between ``lo`` and ``hi``); returns ``lo`` if even ``lo`` responds."""
    if responds(config, lo, link, **kw) >= RESPONSE_FRACTION:
        return lo
    if responds(config, hi, link, **kw) < RESPONSE_FRACTION:
        return float("inf")
    for _ in range(iters):
        mid = float(np.sqrt(lo * hi))
        if responds(config, mid, link, **kw) >= RESPONSE_FRACTION:
            hi = mid
        else:
            lo = mid
    return hi


def fig9_metrics(config: ServoConfig | None, link: str = "free", amplitude: float = 1.0,
                 half_period_s: float = 0.25, n_half: int = 6, seed: int = 0,
                 actuation_offset_s: float | None = None) -> tuple[StepMetrics, Trace]:
    """Rise / overshoot / steady-state error of the measured torque for one square wave
    (``actuation_offset_s``: see ``run_torque``)."""
    period = config.period_s if config else 0.002
    tr = run_torque(make_rig(link, seed), square_wave(amplitude, half_period_s, n_half, period), config,
                    constrained=(link == "locked"), actuation_offset_s=actuation_offset_s)
    return step_metrics(tr.tau_meas, amplitude, half_period_s, period), tr


# --------------------------------------------------------------------------- Fig 10
@dataclass(frozen=True)
class LeadLag:
    """Continuous outer position compensator Kp (1 + s/w_z)/(1 + s/w_p) (s + w_l)/(s + w_l/beta).

    Designed for the torque-controlled link 1/(s (I_3 s + f_3)) (Table II): crossover ~60 rad/s,
    30 deg of lead centred there, a lag that adds gain below ~6 rad/s.
    """

    kp: float = 870.0
    """Proportional gain [N.m/rad]."""
    w_z: float = 34.6
    """Lead zero [rad/s]."""
    w_p: float = 104.0
    """Lead pole [rad/s]."""
    w_l: float = 6.0
    """Lag zero [rad/s]."""
    beta: float = 4.0
    """Lag ratio (low-frequency gain boost) [-]."""

    def discretise(self, period_s: float) -> CompensatorCoeffs:
        """Tustin equivalent at ``period_s`` [s] as a CompensatorCoeffs (rad in, N.m out)."""
        num = self.kp * np.polymul([1.0 / self.w_z, 1.0], [1.0, self.w_l])
        den = np.polymul([1.0 / self.w_p, 1.0], [1.0, self.w_l / self.beta])
        nz, dz, _ = scipy.signal.cont2discrete((num, den), period_s, method="bilinear")
        nz = np.atleast_1d(np.squeeze(nz))
        return CompensatorCoeffs(tuple(nz / dz[0]), tuple(dz / dz[0]), 1.0, "lead-lag")


FAST_OUTER = LeadLag(kp=870.0 * 9, w_z=34.6 * 3, w_p=104.0 * 3, w_l=6.0 * 3)
"""The same lead/lag scaled to 3x the crossover (~180 rad/s): what a faster inner loop affords."""


def run_position(rig, theta_ref: np.ndarray, config: ServoConfig | None, outer: LeadLag | None = None,
                 period_s: float = 0.002, tau_limit: float = 70.0) -> Trace:
    """Outer lead/lag position loop around the torque servo (``config``) or, with config=None,
    around the open-loop amplifier U = gamma_d / (N k_m g_a) (Fig 10(a))."""
    p = ActuatorParams()
    period = config.period_s if config else period_s
    pos = DiscreteCompensator((outer or LeadLag()).discretise(period))
    law = TorqueServoLaw(config, 1) if config else None
    offset = law.actuation_offset_s if law else (config.computation_delay_s if config else 0.0)
    n = theta_ref.size
    meas, true, us, th, cmd = (np.zeros(n) for _ in range(5))
    y, theta, u_prev, w, th_prev = 0.0, 0.0, 0.0, 0.0, 0.0
    for k in range(n):
        tau_d = pos.step(theta_ref[k], theta, -tau_limit, tau_limit)
        if law:
            u = float(law([tau_d], [y], [False], motor_velocity=[w])[0])
        else:
            u = float(np.clip(tau_d / p.static_volts_to_torque, -10.0, 10.0))
        out = _apply(rig, u_prev, u, period, offset)
        u_prev, y, theta = u, out.torque_measured, out.link_angle
        w, th_prev = (out.motor_angle - th_prev) / period, out.motor_angle
        meas[k], true[k], us[k], th[k], cmd[k] = y, out.joint_torque, u, theta, tau_d
    return Trace(np.arange(n) * period, cmd, meas, true, us, th, theta_ref)


@dataclass
class TrackingMetrics:
    """Fig 10 tracking error over the last full cycle of the sinusoid."""

    peak_error: float
    """max |theta_ref - theta| / amplitude [-] (the paper's "approximately 14 percent")."""
    rms_error: float
    """rms(theta_ref - theta) / rms(theta_ref) [-]."""


def tracking_metrics(tr: Trace, amplitude: float, freq_hz: float) -> TrackingMetrics:
    """Errors of ``tr`` over its last 1/freq_hz seconds."""
    period = tr.t[1] - tr.t[0]
    m = int(round(1.0 / (freq_hz * period)))
    e = (tr.theta_ref - tr.theta)[-m:]
    return TrackingMetrics(float(np.max(np.abs(e)) / amplitude),
                           float(np.sqrt(np.mean(e**2)) / np.sqrt(np.mean(tr.theta_ref[-m:] ** 2))))


def fig10(config: ServoConfig | None, amplitude: float = 0.1, freq_hz: float = 1.0, cycles: int = 3,
          seed: int = 0, period_s: float = 0.002, outer: LeadLag | None = None) -> tuple[TrackingMetrics, Trace]:
    """1 Hz, 0.1 rad sinusoidal tracking on the free-link rig."""
    period = config.period_s if config else period_s
    t = np.arange(int(round(cycles / (freq_hz * period)))) * period
    ref = amplitude * np.sin(2 * np.pi * freq_hz * t)
    tr = run_position(make_rig("free", seed), ref, config, outer, period_s=period)
    return tracking_metrics(tr, amplitude, freq_hz), tr


# --------------------------------------------------------------------------- report
def _row(name: str, m: StepMetrics, thr: float | None = None, thr_ol: float | None = None) -> dict:
    d = {"case": name, "rise_s": m.rise_s, "overshoot": m.overshoot,
         "steady_state_error": m.steady_state_error, "settling_s": m.settling_s, "response_ratio": m.response_ratio}
    if m.response_ratio < RESPONSE_FRACTION:  # no response: step metrics are meaningless
        d.update(rise_s=None, overshoot=None, steady_state_error=None, settling_s=None)
    if thr is not None:
        d["effective_friction_nm"] = thr  # 0.005 = the search's lower bound (responds even there)
        if thr_ol:
            d["friction_reduction"] = 1.0 - thr / thr_ol
    return d


def paper_dc_analysis(params: ActuatorParams | None = None, f_m: float = 8.0e-3,
                      coulomb_link_nm: float = 1.275) -> dict:
    """Why eq (23) as printed gives a large steady-state error (dc loop gains and linear errors).

    - eq (22) model: L(1) = G(1) H(1) with G(1) = g_a k_m g_s N k_s / (I_m omega^2);
    - rig, link locked: the static gain is N k_m g_a g_s (eq 21 at s = 0);
    - rig, link free and moving: the motor viscous friction f_m (not in eq 19) adds N^2 f_m to f_3,
      so the static gain drops by 1 + N^2 f_m / f_3; the Coulomb friction (link-equivalent
      ``coulomb_link_nm``) is then divided by that factor and by 1 + L.
    ``f_m`` and ``coulomb_link_nm`` are sim_plant's joint-3 values (pfeffer_joint3).
    """
    from torque_servo.design import PAPER_EQ23_CONSTRAINED, PAPER_EQ23_FREE, discrete_plant, loop_margins

    p = params or ActuatorParams()
    l22 = loop_margins(discrete_plant(p, "free"), PAPER_EQ23_FREE, 0.002).dc_loop_gain
    g_locked = p.N * p.k_m * p.g_a * p.g_s
    drag = 1.0 + p.N**2 * f_m / p.f_3
    l_free = g_locked / drag * PAPER_EQ23_FREE.dc_gain()
    l_locked = g_locked * PAPER_EQ23_CONSTRAINED.dc_gain()
    return {
        "eq22_dc_loop_gain_free": l22, "eq22_linear_sse_free": 1 / (1 + l22),
        "rig_dc_loop_gain_free": l_free, "rig_linear_sse_free": 1 / (1 + l_free),
        "rig_coulomb_error_free_nm": coulomb_link_nm / drag / (1 + l_free),
        "rig_dc_loop_gain_locked": l_locked, "rig_linear_sse_locked": 1 / (1 + l_locked),
        "motor_viscous_drag_factor": drag,
    }


def run_fig9(amplitude: float = 1.0) -> dict:
    """Fig 9 on the free and locked rig: thresholds, metrics, traces (for plotting)."""
    res = {"definition": (f"effective friction = smallest square-wave amplitude (+-A, 0.25 s half period) whose "
                          f"settled measured-torque swing is >= {RESPONSE_FRACTION:.0%} of the commanded swing "
                          f"and significant (> 4 standard errors); metrics at A = {amplitude} N.m"),
           "paper": PAPER_FIG9, "paper_compensator_dc_analysis": paper_dc_analysis(), "rows": [], "traces": {}}
    configs = {"open loop": None, "eq23 as printed": paper_config(), "redesign 500 Hz": redesigned_config(),
               "redesign 1 kHz": redesigned_config(1000.0)}
    for link in ("free", "locked"):
        thr_ol = effective_friction(None, link)
        for name, cfg in configs.items():
            thr = thr_ol if cfg is None else effective_friction(cfg, link)
            m, tr = fig9_metrics(cfg, link, amplitude)
            res["rows"].append({"link": link, **_row(name, m, thr, None if cfg is None else thr_ol)})
            res["traces"][(link, name)] = tr
    return res


def run_fig10() -> dict:
    """Fig 10: tracking without / with the torque loop (eq 23 and our redesign)."""
    res = {"rows": [], "traces": {}, "paper_tracking_error": 0.14}
    cases = {"no torque feedback": (None, None), "eq23 as printed": (paper_config(), None),
             "redesign 500 Hz": (redesigned_config(), None), "redesign 1 kHz": (redesigned_config(1000.0), None),
             "redesign 500 Hz, 3x outer": (redesigned_config(), FAST_OUTER),
             "redesign 1 kHz, 3x outer": (redesigned_config(1000.0), FAST_OUTER)}
    for name, (cfg, outer) in cases.items():
        m, tr = fig10(cfg, outer=outer)
        res["rows"].append({"case": name, **asdict(m), "max_abs_u_v": float(np.max(np.abs(tr.u)))})
        if outer is None:
            res["traces"][name] = tr
    return res


def run_rate_delay() -> dict:
    """500 Hz vs 1 kHz, delay 0 / 0.4 ms (designed for), and 0.4 ms not accounted for in design."""
    rows = []
    p = ActuatorParams()
    cases = [
        ("eq23, 500 Hz", paper_config(0.0), 0.0),
        ("eq23, 500 Hz", paper_config(PAPER_DELAY), PAPER_DELAY),
        ("redesign, 500 Hz", redesigned_config(500.0, 0.0), 0.0),
        ("redesign, 500 Hz", redesigned_config(500.0, PAPER_DELAY), PAPER_DELAY),
        ("redesign, 1 kHz", redesigned_config(1000.0, 0.0), 0.0),
        ("redesign, 1 kHz", redesigned_config(1000.0, PAPER_DELAY), PAPER_DELAY),
    ]
    # designed for zero delay, run with the paper's 0.4 ms
    for rate in (500.0, 1000.0):
        c0 = redesigned_config(rate, 0.0)
        cases.append((f"redesign {rate:g} Hz, delay ignored in design",
                      replace(c0, computation_delay_s=PAPER_DELAY), PAPER_DELAY))
    for name, cfg, delay in cases:
        m, _ = fig9_metrics(cfg, "free")
        ml, _ = fig9_metrics(cfg, "locked")
        tm, _ = fig10(cfg)
        free = cfg.free if isinstance(cfg.free, CompensatorCoeffs) else cfg.free[0]
        marg = loop_margins(discrete_plant(p, "free", cfg.period_s, delay, "full"), free, cfg.period_s)
        rows.append({"case": name, "rate_hz": cfg.rate_hz, "delay_s": delay,
                     "free_rise_s": m.rise_s, "free_overshoot": m.overshoot, "free_sse": m.steady_state_error,
                     "locked_rise_s": ml.rise_s, "locked_overshoot": ml.overshoot, "locked_sse": ml.steady_state_error,
                     "tracking_peak_error": tm.peak_error,
                     "gm_db_full_model": marg.gain_margin_db, "pm_deg_full_model": marg.phase_margin_deg})
    return {"rows": rows}


def _fmt_table(rows: list[dict], keys: list[str]) -> str:
    def f(v):
        if isinstance(v, float):
            return f"{v:.4g}"
        return str(v)
    w = [max(len(k), *(len(f(r.get(k, ""))) for r in rows)) for k in keys]
    out = ["  ".join(k.ljust(n) for k, n in zip(keys, w))]
    out += ["  ".join(f(r.get(k, "")).ljust(n) for k, n in zip(keys, w)) for r in rows]
    return "\n".join(out)


def _plot_fig9(res: dict, path: Path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(3, 1, figsize=(8, 9))
    tr = res["traces"][("free", "open loop")]
    ax[0].plot(tr.t, tr.tau_cmd, "k--", lw=0.8, label="command")
    ax[0].plot(tr.t, tr.tau_meas, label="measured, open loop")
    ax[0].set_title("(a) open loop, free link")
    for name in ("eq23 as printed", "redesign 500 Hz"):
        tr = res["traces"][("free", name)]
        ax[1].plot(tr.t, tr.tau_meas, label=name)
        sl = (tr.t >= 0.24) & (tr.t < 0.34)
        ax[2].plot(tr.t[sl], tr.tau_meas[sl], ".-", label=name)
    tr = res["traces"][("free", "redesign 500 Hz")]
    ax[1].plot(tr.t, tr.tau_cmd, "k--", lw=0.8, label="command")
    sl = (tr.t >= 0.24) & (tr.t < 0.34)
    ax[2].plot(tr.t[sl], tr.tau_cmd[sl], "k--", lw=0.8)
    ax[1].set_title("(b) closed loop, free link")
    ax[2].set_title("(c) closed loop, expanded time scale")
    for a in ax:
        a.set_xlabel("t [s]")
        a.set_ylabel("joint torque [N m]")
        a.legend(fontsize=8)
        a.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _plot_fig10(res: dict, path: Path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    first = next(iter(res["traces"].values()))
    ax[0].plot(first.t, first.theta_ref, "k--", lw=0.8, label="reference")
    for name, tr in res["traces"].items():
        ax[0].plot(tr.t, tr.theta, label=name)
        ax[1].plot(tr.t, tr.theta_ref - tr.theta, label=name)
    ax[0].set_ylabel("link angle [rad]")
    ax[1].set_ylabel("tracking error [rad]")
    ax[1].set_xlabel("t [s]")
    for a in ax:
        a.legend(fontsize=8)
        a.grid(alpha=0.3)
    ax[0].set_title("Fig 10: 1 Hz, 0.1 rad tracking, lead/lag outer loop")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(out_dir: Path = OUT_DIR) -> dict:
    """Run all experiments, write plots + JSON to ``out_dir``, print the metrics tables."""
    out_dir.mkdir(parents=True, exist_ok=True)
    f9 = run_fig9()
    _plot_fig9(f9, out_dir / "fig9_square_wave.png")
    f10 = run_fig10()
    _plot_fig10(f10, out_dir / "fig10_tracking.png")
    rd = run_rate_delay()
    keys9 = ["link", "case", "effective_friction_nm", "friction_reduction", "rise_s", "overshoot",
             "steady_state_error", "settling_s", "response_ratio"]
    text = ["Fig 9 (" + f9["definition"] + ")",
            "paper: 97 % friction reduction, rise < 0.01 s, overshoot 30 %, steady-state error 7 %",
            _fmt_table(f9["rows"], keys9),
            "eq (23) as printed, dc analysis: " + ", ".join(
                f"{k}={v:.3g}" for k, v in f9["paper_compensator_dc_analysis"].items()),
            "", "Fig 10 (paper: ~14 % tracking error with torque feedback)",
            _fmt_table(f10["rows"], ["case", "peak_error", "rms_error", "max_abs_u_v"]),
            "", "Rate and computation delay (paper: 0.4 ms)",
            _fmt_table(rd["rows"], ["case", "rate_hz", "delay_s", "free_rise_s", "free_overshoot", "free_sse",
                                    "locked_sse", "tracking_peak_error", "gm_db_full_model", "pm_deg_full_model"])]
    print("\n".join(text))
    (out_dir / "results.txt").write_text("\n".join(text) + "\n")
    report = {"fig9": {k: v for k, v in f9.items() if k != "traces"},
              "fig10": {k: v for k, v in f10.items() if k != "traces"},
              "rate_delay": rd}
    (out_dir / "metrics.json").write_text(json.dumps(report, indent=2, default=float))
    return report


if __name__ == "__main__":
    main()
