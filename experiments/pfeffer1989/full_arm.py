"""Pfeffer, Khatib & Hake 1989 Fig 9 and Fig 10 on every joint of the flexible PUMA 560.

Lockstep against ``sim_plant.Plant`` (5 kHz internal step), like the rig experiments: Fig 9 per
joint (square-wave torque on one joint, the others holding gravity torque) and Fig 10 (1 Hz,
0.1 rad tracking with a lead/lag outer loop plus gravity compensation).  The designs come from
``torque_servo.full_arm`` (robot data only).

    .venv/bin/python -m experiments.pfeffer1989.full_arm [--out DIR] [--processes N]
"""
from __future__ import annotations

import argparse
import json
from dataclasses import asdict, dataclass, replace
from pathlib import Path

import numpy as np

from force_graph import progress
from experiments.common.metrics import (RESPONSE_FRACTION, format_table, json_safe, response_ratio, square_wave,
                                        step_metrics, tracking_metrics)
from experiments.common.output import add_out_argument, out_dir
from experiments.pfeffer1989.rig import LeadLag, Trace, metrics_row
from sim_plant.plant import Plant, PlantConfig
from torque_servo.compensator import DiscreteCompensator
from torque_servo.full_arm import (N_JOINTS, PerJointServoLaw, arm_configs, design_report, home_configuration,
                                   link_inertias, plant_model, puma_drives)


@dataclass
class ArmTrace:
    """One run on the arm, one sample per control period (arrays are (n_samples, 6))."""

    t: np.ndarray
    """Sample times [s]."""
    tau_cmd: np.ndarray
    """Desired joint torques [N.m] (gravity part included)."""
    tau_gravity: np.ndarray
    """Gravity part of the command g(q_encoder) [N.m]."""
    tau_meas: np.ndarray
    """Sensor-implied torques V_s / g_s at the end of the period [N.m]."""
    u: np.ndarray
    """Amplifier commands [V]."""
    q: np.ndarray
    """Encoder link angles theta_m / N [rad]."""
    q_ref: np.ndarray
    """Position references [rad] (q0 for torque tests)."""


def make_plant(seed: int = 0):
    """The flexible PUMA of sim_plant at 5 kHz."""
    return Plant(PlantConfig(seed=seed))


def run_arm(plant, q0, n_samples: int, period_s: float, law: PerJointServoLaw | None, command,
            actuation_offset_s: float | None = None) -> ArmTrace:
    """Lockstep loop: per period the law reads the sensor sample of the end of the previous period,
    ``command(k, q_encoder, gravity)`` gives the desired torques (and the position reference), and
    U reaches the amplifiers after the law's fractional computation delay (previous U held).

    ``law=None`` is the open loop U = gamma_d / (N k_m g_a) of Fig 9(a) / Fig 10(a).
    ``command`` returns (tau_d [N.m], q_ref [rad]).
    ``actuation_offset_s`` [s] overrides the law's fractional delay; 0 is the timing of sim_plant's
    lockstep node, which applies U from t_k on (``experiments.pfeffer1989.fig9_arm_graph``).
    """
    out = plant.reset(q0)
    kmga_n = np.array([d.gear_ratio * d.torque_constant * d.amp_gain for d in plant.drives])
    u_max = np.array([d.amp_limit for d in plant.drives])
    offset = (law.actuation_offset_s if law else 0.0) if actuation_offset_s is None else actuation_offset_s
    if not (np.isfinite(offset) and 0.0 <= offset < period_s):
        raise ValueError(f"actuation_offset_s must be in [0, period_s), got {offset!r}")
    nv = plant.nv
    rec = {k: np.zeros((n_samples, nv)) for k in ("cmd", "grav", "meas", "u", "q", "ref")}
    y, q_enc, th_prev = out.torque_measured, out.position, out.motor_angle
    u_prev, w = plant.gravity_comp_voltage(q_enc), np.zeros(nv)
    for k in range(n_samples):
        grav = plant.gravity_torque(q_enc)
        tau_d, q_ref = command(k, q_enc, grav)
        u = law(tau_d, y, None, motor_velocity=w) if law else np.clip(tau_d / kmga_n, -u_max, u_max)
        if offset > 0.0:
            plant.step_control_period(u_prev, offset)
            out = plant.step_control_period(u, period_s - offset)
        else:
            out = plant.step_control_period(u, period_s)
        u_prev, y, q_enc = u, out.torque_measured, out.position
        w, th_prev = (out.motor_angle - th_prev) / period_s, out.motor_angle
        for key, v in (("cmd", tau_d), ("grav", grav), ("meas", y), ("u", u), ("q", q_enc), ("ref", q_ref)):
            rec[key][k] = v
    return ArmTrace(np.arange(n_samples) * period_s, rec["cmd"], rec["grav"], rec["meas"], rec["u"], rec["q"],
                    rec["ref"])


def max_link_torque(drive) -> float:
    """Largest link torque the amplifier can command, N k_m g_a u_max [N.m] (eq 17)."""
    return drive.gear_ratio * drive.torque_constant * drive.amp_gain * drive.amp_limit


def friction_search_limit(drive, link_inertia: float, half_period_s: float = 0.25) -> float:
    """Upper end of the effective-friction search [N.m]: half the amplifier torque; for a link whose
    time constant I / f_l is below a tenth of the half period (the wrist: 1..8 ms) at most half the torque
    f_l omega_nl that the free link carries at the motor's no-load speed omega_nl N = tau_o / beta_o
    (Lawrence eq 2-2). Beyond it the free-link response collapses and the bisection, which assumes
    a response that grows with amplitude, would be misled."""
    hi = 0.5 * max_link_torque(drive)
    if link_inertia / drive.link_viscous < 0.1 * half_period_s and drive.back_emf > 0:
        hi = min(hi, 0.5 * drive.link_viscous * drive.stall_torque / drive.back_emf / drive.gear_ratio)
    return hi


# --------------------------------------------------------------------------- Fig 9 on the arm
FIG9_AMPLITUDES_NM = (1.0, 1.0, 1.0, 0.2, 0.2, 0.2)
"""Square-wave amplitude of the Fig 9 metrics per joint [N.m]: the rig's 1 N m (Sec. IV) for joints
1-3. A free wrist link cannot carry 1 N m for a 0.25 s half period: the shaft torque then drives
the link to tau / f_l = 3.3..5 rad/s, i.e. a motor speed of 250..380 rad/s, beyond what the motor
reaches against its back-EMF (no-load 300 rad/s) and f_m, so the torque collapses; 0.2 N m keeps the
motor below 80 rad/s."""


def square_wave_run(joint: int, amplitude: float, law_factory, period_s: float, half_period_s: float = 0.25,
                    n_half: int = 6, seed: int = 0, q0=None,
                    actuation_offset_s: float | None = None) -> tuple[np.ndarray, ArmTrace]:
    """Square wave of ``amplitude`` [N.m] on ``joint`` on top of its gravity torque, every other
    joint commanded its gravity torque g(q). Returns (square-wave part of the measured torque of
    ``joint`` = tau_meas - g_cmd [N.m], trace). ``actuation_offset_s``: see ``run_arm``."""
    q0 = home_configuration() if q0 is None else q0
    sq = square_wave(amplitude, half_period_s, n_half, period_s)

    def command(k, q, grav):
        tau = grav.copy()
        tau[joint] += sq[k]
        return tau, q0

    law = law_factory() if law_factory else None
    tr = run_arm(make_plant(seed), q0, sq.size, period_s, law, command, actuation_offset_s)
    return tr.tau_meas[:, joint] - tr.tau_gravity[:, joint], tr


def arm_responds(joint: int, amplitude: float, law_factory, period_s: float) -> float:
    """``experiments.response_ratio`` of a 4-half-period square wave on ``joint`` [-]."""
    y, _ = square_wave_run(joint, amplitude, law_factory, period_s, n_half=4)
    return response_ratio(y, amplitude, 0.25, period_s)


def arm_effective_friction(joint: int, law_factory, period_s: float, hi: float, lo: float = 0.005,
                           iters: int = 7) -> float:
    """Smallest square-wave amplitude [N.m] with response ratio >= ``experiments.RESPONSE_FRACTION``
    on ``joint`` of the arm (log bisection in [lo, hi]; ``lo`` if even that responds, inf if ``hi``
    does not) -- the rig's definition of effective friction."""
    if arm_responds(joint, lo, law_factory, period_s) >= RESPONSE_FRACTION:
        return lo
    if arm_responds(joint, hi, law_factory, period_s) < RESPONSE_FRACTION:
        return float("inf")
    for _ in range(iters):
        mid = float(np.sqrt(lo * hi))
        if arm_responds(joint, mid, law_factory, period_s) >= RESPONSE_FRACTION:
            hi = mid
        else:
            lo = mid
    return hi


class LawFactory:
    """Picklable maker of a fresh ``PerJointServoLaw`` (configs designed once)."""

    def __init__(self, configs):
        self.configs = configs

    def __call__(self) -> PerJointServoLaw:
        return PerJointServoLaw(self.configs)


def _fig9_cases() -> dict:
    return {"open loop": (None, 0.002), "closed loop 500 Hz": (LawFactory(arm_configs(500.0)), 0.002),
            "closed loop 1 kHz": (LawFactory(arm_configs(1000.0)), 0.001)}


def fig9_joint(joint: int, amplitude: float | None = None, friction_search: bool = True) -> dict:
    """Fig 9 on one joint of the arm: metrics (``experiments.step_metrics``) and effective friction,
    open loop and closed loop at 500 Hz and 1 kHz. Returns rows and traces."""
    amplitude = FIG9_AMPLITUDES_NM[joint] if amplitude is None else amplitude
    drive = puma_drives()[joint]
    hi = friction_search_limit(drive, float(link_inertias(plant_model(), home_configuration())[0][joint]))
    rows, traces, thr_ol = [], {}, None
    for name, (factory, period) in _fig9_cases().items():
        y, tr = square_wave_run(joint, amplitude, factory, period)
        m = step_metrics(y, amplitude, 0.25, period)
        thr = arm_effective_friction(joint, factory, period, hi) if friction_search else None
        if factory is None:
            thr_ol = thr
        row = metrics_row(name, m, thr, thr_ol if factory is not None and np.isfinite(thr_ol) else None)
        if thr is not None and not np.isfinite(thr):  # no response up to the search limit
            row.update(effective_friction_nm=None, effective_friction_above_nm=hi)
        elif factory is not None and thr is not None and not np.isfinite(thr_ol):
            row["friction_reduction_at_least"] = 1.0 - thr / hi  # open loop beyond the search limit
        drift = np.abs(tr.q - tr.q[0])
        drift[:, joint] = 0.0
        row.update(joint=joint + 1, amplitude_nm=amplitude, max_abs_u_v=float(np.max(np.abs(tr.u[:, joint]))),
                   drift_joints123_rad=float(np.max(drift[:, :3])), drift_wrist_rad=float(np.max(drift[:, 3:])),
                   stiction_link_nm=drive.stiction * drive.gear_ratio, search_limit_nm=hi)
        rows.append(row)
        traces[name] = (tr.t, y)
    return {"rows": rows, "traces": traces}


# --------------------------------------------------------------------------- Fig 10 on the arm
def outer_loops(inertia=None, drives=None, crossover_rad_s: float = 60.0):
    """Per-joint lead/lag (``experiments.LeadLag``): the rig's design (for I_3 = 0.336 kg.m^2,
    f_3 = 14.7 N.m.s/rad) with kp scaled by |j w_c I_j + f_j| / |j w_c I_3 + f_3| so that every
    torque-controlled link 1/(s (I_j s + f_j)) keeps the ~60 rad/s crossover."""
    drives = drives if drives is not None else puma_drives()
    if inertia is None:
        inertia = link_inertias(plant_model(), home_configuration())[0]
    base = LeadLag()
    ref = abs(1j * crossover_rad_s * 0.336 + 14.7)
    return [replace(base, kp=base.kp * abs(1j * crossover_rad_s * i_j + d.link_viscous) / ref)
            for i_j, d in zip(inertia, drives)]


PAPER_FIG10_ERROR = 0.14
"""Fig 10 tracking error with torque feedback, "approximately 14 percent" (Sec. IV)."""


def tracking_run(joint: int, law_factory, period_s: float, amplitude: float = 0.1, freq_hz: float = 1.0,
                 cycles: int = 3, seed: int = 0, q0=None):
    """Fig 10 on the arm: ``joint`` tracks q0_j + amplitude sin(2 pi f t) [rad], every other joint
    holds q0, each with its lead/lag (``outer_loops``) plus gravity compensation g(q). Returns
    (``experiments.TrackingMetrics`` of ``joint``, trace)."""
    q0 = home_configuration() if q0 is None else np.asarray(q0, dtype=float)
    drives = puma_drives()
    loops = [DiscreteCompensator(ll.discretise(period_s)) for ll in outer_loops(drives=drives)]
    lim = np.array([0.8 * max_link_torque(d) for d in drives])
    n = int(round(cycles / (freq_hz * period_s)))
    ref = amplitude * np.sin(2 * np.pi * freq_hz * np.arange(n) * period_s)

    def command(k, q, grav):
        q_ref = q0.copy()
        q_ref[joint] += ref[k]
        tau = np.array([c.step(q_ref[j] - q0[j], q[j] - q0[j], -lim[j], lim[j]) for j, c in enumerate(loops)])
        return tau + grav, q_ref

    law = law_factory() if law_factory else None
    tr = run_arm(make_plant(seed), q0, n, period_s, law, command)
    one = Trace(tr.t, tr.tau_cmd[:, joint], tr.tau_meas[:, joint], tr.tau_meas[:, joint], tr.u[:, joint],
                tr.q[:, joint] - q0[joint], tr.q_ref[:, joint] - q0[joint])
    return tracking_metrics(one, amplitude, freq_hz), tr


def _fig10_cases() -> dict:
    return {"no torque feedback": (None, 0.002), "torque feedback 500 Hz": (LawFactory(arm_configs(500.0)), 0.002),
            "torque feedback 1 kHz": (LawFactory(arm_configs(1000.0)), 0.001)}


def fig10_joint(joint: int) -> dict:
    """Fig 10 for ``joint``: tracking error without / with torque feedback (500 Hz, 1 kHz)."""
    rows, traces = [], {}
    for name, (factory, period) in _fig10_cases().items():
        m, tr = tracking_run(joint, factory, period)
        q0 = tr.q_ref[0]
        rows.append({"joint": joint + 1, "case": name, **asdict(m),
                     "max_abs_u_v": float(np.max(np.abs(tr.u[:, joint]))),
                     "others_max_error_rad": float(np.max(np.abs(np.delete(tr.q - q0, joint, axis=1))))})
        traces[name] = (tr.t, tr.q_ref[:, joint] - q0[joint], tr.q[:, joint] - q0[joint])
    return {"rows": rows, "traces": traces}


def _job(task: tuple[str, int]) -> tuple[str, int, dict]:
    kind, joint = task
    return kind, joint, (fig9_joint(joint) if kind == "fig9" else fig10_joint(joint))


# --------------------------------------------------------------------------- report
def _plot(f9: dict, f10: dict, out_dir: Path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(3, 2, figsize=(11, 9), sharex=True)
    for j, ax in enumerate(axes.T.ravel()):
        for name, (t, y) in f9[j]["traces"].items():
            ax.plot(t, y, lw=0.9, label=name)
        ax.plot(t, FIG9_AMPLITUDES_NM[j] * np.sign(np.sin(np.pi * t / 0.25 + 1e-9)), "k--", lw=0.6, label="command")
        ax.set_title(f"joint {j + 1} (+-{FIG9_AMPLITUDES_NM[j]:g} N m)", fontsize=9)
        ax.set_ylabel("tau - g [N m]")
        ax.grid(alpha=0.3)
    axes[0, 0].legend(fontsize=7)
    for ax in axes[-1]:
        ax.set_xlabel("t [s]")
    fig.suptitle("Fig 9 on the PUMA: square wave on one joint, the others holding gravity torque")
    fig.tight_layout()
    fig.savefig(out_dir / "fig9_square_wave_per_joint.png", dpi=100)
    plt.close(fig)

    fig, axes = plt.subplots(3, 2, figsize=(11, 9), sharex=True)
    for j, ax in enumerate(axes.T.ravel()):
        for name, (t, r, q) in f10[j]["traces"].items():
            ax.plot(t, r - q, lw=0.9, label=name)
        ax.set_title(f"joint {j + 1}: tracking error (ref 0.1 rad, 1 Hz)", fontsize=9)
        ax.set_ylabel("error [rad]")
        ax.grid(alpha=0.3)
    axes[0, 0].legend(fontsize=7)
    for ax in axes[-1]:
        ax.set_xlabel("t [s]")
    fig.suptitle("Fig 10 on the PUMA: lead/lag + gravity compensation, with and without torque feedback")
    fig.tight_layout()
    fig.savefig(out_dir / "fig10_tracking_per_joint.png", dpi=100)
    plt.close(fig)

    fig, ax = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    t, r, _ = f10[2]["traces"]["no torque feedback"]
    ax[0].plot(t, r, "k--", lw=0.8, label="reference")
    for name, (t, r, q) in f10[2]["traces"].items():
        ax[0].plot(t, q, label=name)
        ax[1].plot(t, r - q, label=name)
    ax[0].set_ylabel("joint 3 angle - q0 [rad]")
    ax[1].set_ylabel("tracking error [rad]")
    ax[1].set_xlabel("t [s]")
    for a in ax:
        a.legend(fontsize=8)
        a.grid(alpha=0.3)
    ax[0].set_title("Fig 10 on the arm, joint 3, 0.1 rad 1 Hz reference")
    ax[1].set_title("joint 3 tracking error, 0.1 rad 1 Hz reference")
    fig.tight_layout()
    fig.savefig(out_dir / "fig10_joint3.png", dpi=110)
    plt.close(fig)


def run(out_dir: Path, processes: int = 2) -> dict:
    """Design report, Fig 9 per joint, Fig 10 per joint; writes results.txt, metrics.json, plots."""
    design_text, robust = design_report()
    tasks = [("fig9", j) for j in range(N_JOINTS)] + [("fig10", j) for j in range(N_JOINTS)]
    tasks.sort(key=lambda t: (t[1] not in (0, 1), t))  # the big joints' friction searches first
    if processes > 1:
        import multiprocessing as mp

        with mp.get_context("fork").Pool(processes) as pool:  # imap keeps the task order, as map did
            done = list(progress.track(pool.imap(_job, tasks, chunksize=1), "full arm", "task", total=len(tasks)))
    else:
        done = [_job(t) for t in progress.track(tasks, "full arm", "task")]
    f9 = {j: r for k, j, r in done if k == "fig9"}
    f10 = {j: r for k, j, r in done if k == "fig10"}
    rows9 = [row for j in range(N_JOINTS) for row in f9[j]["rows"]]
    rows10 = [row for j in range(N_JOINTS) for row in f10[j]["rows"]]
    _plot(f9, f10, out_dir)
    keys9 = ["joint", "amplitude_nm", "case", "effective_friction_nm", "effective_friction_above_nm",
             "friction_reduction", "friction_reduction_at_least", "rise_s", "overshoot", "steady_state_error",
             "settling_s", "response_ratio", "max_abs_u_v", "drift_joints123_rad", "drift_wrist_rad"]
    text = [design_text, "",
            f"Fig 9 on the arm (+-A square wave, A = {FIG9_AMPLITUDES_NM} N m per joint, 0.25 s half period, on one "
            "joint on top of its gravity torque; the other joints commanded g(q); metrics on tau_meas - g_cmd; "
            "effective friction as on the rig, searched up to friction_search_limit)",
            "paper (joint 3 rig): 97 % friction reduction, rise < 0.01 s, overshoot 30 %, steady-state error 7 %",
            format_table(rows9, keys9), "",
            f"Fig 10 on the arm (1 Hz, 0.1 rad about q_home on one joint, all joints lead/lag + g(q); paper: "
            f"~{PAPER_FIG10_ERROR:.0%} with torque feedback)",
            format_table(rows10, ["joint", "case", "peak_error", "rms_error", "max_abs_u_v", "others_max_error_rad"])]
    print("\n".join(text))
    (out_dir / "results.txt").write_text("\n".join(text) + "\n")
    report = {"design_robustness": [{**asdict(r), "joint": r.joint + 1} for r in robust],
              "fig9": rows9, "fig10": rows10,
              "fig9_amplitudes_nm": FIG9_AMPLITUDES_NM, "paper_fig10_error": PAPER_FIG10_ERROR}
    (out_dir / "metrics.json").write_text(json.dumps(json_safe(report), indent=2, default=float))
    return report


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    add_out_argument(ap, "pfeffer1989", "full_arm")
    ap.add_argument("--processes", type=int, default=2, help="worker processes (default 2)")
    args = ap.parse_args(argv)
    out = out_dir(args.out)
    run(out, args.processes)
    progress.done([out])
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
