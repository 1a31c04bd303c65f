# Volpe & Khosla 1993 (docs/README.md#volpe1993): its claims in docs/reproduction.md, each
# citing the paper's equation or figure, and the producers of the results they read.
# Schema and key paths: experiments/report.py, experiments/common/keypath.py.
paper: Volpe & Khosla 1993

producers:
  - folder: volpe_khosla1993/comparison
    command: python -m experiments.volpe_khosla1993.comparison --out docs/experiments/results/volpe_khosla1993/comparison
    copied_from: out/volpe_khosla1993/comparison/results.json
    note: >-
      seed 0, all strategies; 10 min at load 7; its results.md equals
      docs/experiments/volpe_khosla1993/results.md
  - folder: volpe_khosla1993/graph_comparison
    command: python -m experiments.volpe_khosla1993.graph_comparison --out docs/experiments/results/volpe_khosla1993/graph_comparison
    copied_from: out/volpe_khosla1993/graph_comparison/results.json
    note: node processes over DDS, lockstep; about 3 min
  - folder: volpe_khosla1993/velocity_study
    command: python -m experiments.volpe_khosla1993.velocity_study --out docs/experiments/results/volpe_khosla1993/velocity_study
  - folder: volpe_khosla1993/routine_timing
    command: python -m experiments.report --capture routine_timing
    capture: bench.routine_timing --reps 500 --batches 3
    note: bench/routine_timing.py build_rows(reps=500, batches=3); machine load recorded in the JSON

claims:
  - claim: integral control is the best tracker (Fig 13)
    paper_says: zero steady error
    template: "I: steady error {0:+.3f} N at 10 N, {1:+.3f} N at 20 N; P (K_fp 0.5): {2:.2f} N, {3:.2f} N"
    file: volpe_khosla1993/comparison/results.json
    ours:
      - tracking["I K_fi=22.5"].ss_error_10N
      - tracking["I K_fi=22.5"].ss_error_20N
      - tracking["P K_fp=0.5"].ss_error_10N
      - tracking["P K_fp=0.5"].ss_error_20N
    plot: docs/experiments/volpe_khosla1993/fig13_integral.png
    differs: >-
      We run K_v = 500 N s/m, not 10: integral control on our arm is unstable below K_v ≈ Λ_zz K_fi (Routh);
      the K_v = 10 row below shows it.

  - claim: integral with the paper's K_v = 10
    paper_says: stable
    template: "contact losses {0}, overshoot {1:.0f} %, stable: {2}"
    file: volpe_khosla1993/comparison/results.json
    ours:
      - tracking["I K_fi=22.5 (K_v=10)"].contact_losses
      - tracking["I K_fi=22.5 (K_v=10)"].overshoot_pct
      - tracking["I K_fi=22.5 (K_v=10)"].stable
    plot: docs/experiments/volpe_khosla1993/fig13_integral.png
    differs: The CMU DD Arm II's direct drives damp by themselves; our torque-servoed PUMA does not.

  - claim: "P: steady error no stable gain removes; oscillates more with gain (Fig 14)"
    paper_says: (qualitative)
    template: "K_fp 0.5 → 2: error {0:.2f} → {1:.2f} N, ripple {2:.2f} → {3:.2f} N"
    file: volpe_khosla1993/comparison/results.json
    ours:
      - tracking["P K_fp=0.5"].ss_error_10N
      - tracking["P K_fp=2"].ss_error_10N
      - tracking["P K_fp=0.5"].ripple_10N
      - tracking["P K_fp=2"].ripple_10N
    plot: docs/experiments/volpe_khosla1993/fig14_proportional.png

  - claim: P equals impedance control (eq 22)
    paper_says: identical
    template: steady error {0:.3f} vs {1:.3f} N at 10 N; ramp RMS {2:.3f} vs {3:.3f} N
    file: volpe_khosla1993/comparison/results.json
    ours:
      - tracking["P K_fp=0.5"].ss_error_10N
      - tracking["impedance s.s."].ss_error_10N
      - tracking["P K_fp=0.5"].rms_ramp
      - tracking["impedance s.s."].rms_ramp
    plot: docs/experiments/volpe_khosla1993/step_gains.png

  - claim: PD driven unstable through the filter lag (Figs 9-12)
    paper_says: unstable
    template: >-
      K_fd = 1: {0} contact losses, stable: {1}, oscillation {2:.0f} Hz where a/(s+a) lags {3:.0f}°; K_fd =
      0.3 at K_v = 10: {4} losses
    file: volpe_khosla1993/comparison/results.json
    ours:
      - tracking["PD filt K_fd=1"].contact_losses
      - tracking["PD filt K_fd=1"].stable
      - tracking["PD filt K_fd=1"].freq_hz
      - tracking["PD filt K_fd=1"].filter_lag_deg
      - tracking["PD filt K_fd=0.3 (K_v=10)"].contact_losses
    plot: docs/experiments/volpe_khosla1993/fig09_12_filter_lag.png
    differs: >-
      The paper's K_fd = 0.01 stays stable here (our larger K_v); instability needs an appreciable K_fd, at
      the quarter-cycle filter lag the figure shows.

  - claim: "impact control: stable, bounceless contact (Fig 15)"
    paper_says: no bounce
    template: "bounces at 0.5 m/s: impact control {0}, integral {1}, P {2}"
    file: volpe_khosla1993/comparison/results.json
    ours:
      - impact["impact -> I"].bounces
      - impact["I K_fi=22.5"].bounces
      - impact["P K_fp=0.5"].bounces
    plot: docs/experiments/volpe_khosla1993/fig15_impact.png

  - claim: "through the graph: integral the best tracker, P a steady error (Figs 13, 14)"
    paper_says: zero steady error
    template: >-
      strategy chosen by TaskSpec in opspace_controller: I {0:+.2f} / {1:+.2f} N at 10 / 20 N; P (K_fp 0.5)
      {2:+.2f} / {3:+.2f} N; impedance (eq 22) {4:+.2f} / {5:+.2f} N
    file: volpe_khosla1993/graph_comparison/results.json
    ours:
      - tracking["I K_fi=22.5"].ss_error_10N
      - tracking["I K_fi=22.5"].ss_error_20N
      - tracking["P K_fp=0.5"].ss_error_10N
      - tracking["P K_fp=0.5"].ss_error_20N
      - tracking["impedance s.s."].ss_error_10N
      - tracking["impedance s.s."].ss_error_20N
    plot: docs/experiments/volpe_khosla1993/graph_tracking.png
    differs: >-
      Smaller P error than in-process: the servo decouples with Λ and compensates b~ and g from the
      coefficients node, leaving less disturbance for d/(1 + K_fp).

  - claim: "through the graph: PD with appreciable K_fd unstable; impact control bounceless"
    paper_says: unstable / no bounce
    template: >-
      PD K_fd = 0.3: {0} contact losses, stable: {1}; impact at 0.5 m/s, bounces: impact control {2} (with
      K_fi = 10: {6}), I {3}, P {4}, Khatib PI + eq (48) {5}
    file: volpe_khosla1993/graph_comparison/results.json
    ours:
      - tracking["PD filt K_fd=0.3"].contact_losses
      - tracking["PD filt K_fd=0.3"].stable
      - impact["impact -> I"].bounces
      - impact["I K_fi=22.5"].bounces
      - impact["P K_fp=0.5"].bounces
      - impact["hybrid PI (Khatib)"].bounces
      - impact["impact -> I K_fi=10"].bounces
    plot: docs/experiments/volpe_khosla1993/graph_impact.png
    differs: >-
      With the paper's K_fi = 22.5 impact control loses contact once, at the end of its blend, when the integral
      law pulls the ~30 N left of the 112 N impact peak through 10 N; on our arm K_fi ≤ 15 keeps the contact
      (K_fi = 10: lowest force after the impact 4.3 N; `python bench/impact_gains.py`). In the graph P
      does not bounce (the servo's Λ-decoupled damping k_v,f = 80 1/s is about 1100 N s/m).

  - claim: "hybrid switching: 2 N on / 1 N off at 150 Hz, bidirectional"
    paper_says: 2 N / 1 N
    template: >-
      thresholds as the paper's (comparison.py); contact losses (force to 0, below the 1 N switch-off) in the
      tracking run: impact control {0}, I {1}, PD K_fd = 1 {2}
    file: volpe_khosla1993/comparison/results.json
    ours:
      - tracking["impact -> I"].contact_losses
      - tracking["I K_fi=22.5"].contact_losses
      - tracking["PD filt K_fd=1"].contact_losses
    plot: docs/experiments/volpe_khosla1993/fig15_impact.png
    differs: >-
      The thresholds are set, not measured; results.json counts contact losses, not the switch events
      themselves.

  - claim: "eq (27) velocity: ≈ 45° lag at 12 Hz for a 0.01 s delay (Fig 7)"
    paper_says: ≈ 45°
    template: >-
      lag at 12 Hz for n = 1 / 3 / 5 / 10: {0:.1f} / {1:.1f} / {2:.1f} / {3:.1f}°; contact-mode ζ {4:.4f}
      (ideal {5:.4f}) at n = 10
    file: volpe_khosla1993/velocity_study/velocity_study.json
    ours:
      - rows[n=1].lag_deg
      - rows[n=3].lag_deg
      - rows[n=5].lag_deg
      - rows[n=10].lag_deg
      - rows[n=10].zeta
      - zeta_ideal
    plot: docs/experiments/volpe_khosla1993/fig7_velocity_lag.png
    differs: "Eq (27) is a pure delay of nT/2, 43° for the paper's 0.01 s: the same within reading."

  - claim: "Fig 3 routine timing: invdynamics / fkj() / sgtoft() [µs]"
    paper_says: 714 / 43 / 60
    template: "{0:.1f} / {1:.1f} / {2:.1f}"
    file: volpe_khosla1993/routine_timing/routine_timing.json
    ours:
      - rows[routine="invdynamics"].ours_us
      - rows[routine="fkj()"].ours_us
      - rows[routine="sgtoft()"].ours_us
    differs: >-
      Compiled Pinocchio on a modern core against a 1993 MC3200 board; sgtoft() is Python. Measured on a
      shared, loaded machine: indicative only.

  - claim: "Fig 3 routine timing: xfg() / xfct() / imp() / impct() [µs]"
    paper_says: 578 / 1261 / 550 / 1200
    template: "{0:.0f} / {1:.0f} / {2:.0f} / {3:.0f}; whole 300 Hz servo period {4:.0f}"
    file: volpe_khosla1993/routine_timing/routine_timing.json
    ours:
      - rows[routine="xfg()"].ours_us
      - rows[routine="xfct()"].ours_us
      - rows[routine="imp()"].ours_us
      - rows[routine="impct()"].ours_us
      - rows[routine="servo period"].ours_us
    differs: As above; in our stack the interpreter, not the dynamics, dominates.

  - claim: "Fig 3 routine timing: sincos() / gravcomp() / fkjij() / pid() / xg() [µs]"
    paper_says: 72 / 130 / 151 / 35 / 382
    template: "{0:.1f} / {1:.1f} / {2:.1f} / {3:.1f} / {4:.1f}"
    file: volpe_khosla1993/routine_timing/routine_timing.json
    ours:
      - rows[routine="sincos()"].ours_us
      - rows[routine="gravcomp()"].ours_us
      - rows[routine="fkjij()"].ours_us
      - rows[routine="pid()"].ours_us
      - rows[routine="xg()"].ours_us
    differs: As above.
