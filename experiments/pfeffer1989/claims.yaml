# Pfeffer, Khatib & Hake 1989 (docs/README.md#pfeffer1989): its claims in docs/reproduction.md, each
# citing the paper's equation or figure, and the producers of the results they read.
# Schema and key paths: experiments/report.py, experiments/common/keypath.py.
paper: Pfeffer, Khatib & Hake 1989

producers:
  - folder: pfeffer1989/eq22
    command: python -m experiments.report --capture eq22
    capture: experiments.pfeffer1989.eq22
    note: torque_servo.design.reproduce_eq22 (what `python -m torque_servo.design` prints first)
  - folder: pfeffer1989/rig
    command: python -m experiments.pfeffer1989.rig_report --out docs/experiments/results/pfeffer1989/rig
    note: 220 s at load 7 on 2 cores; identical to docs/experiments/torque_servo/metrics.json
  - folder: pfeffer1989/eq23_alternatives
    command: python -m experiments.pfeffer1989.eq23_alternatives --out docs/experiments/results/pfeffer1989/eq23_alternatives
    note: 92 s at load 7
  - folder: pfeffer1989/full_arm
    command: python -m experiments.pfeffer1989.full_arm --out docs/experiments/results/pfeffer1989/full_arm
    copied_from: docs/experiments/torque_servo/full_arm/metrics.json
    note: about 60 s on 2 cores
  - folder: pfeffer1989/fig9_graph
    command: python -m experiments.pfeffer1989.fig9_graph --out docs/experiments/results/pfeffer1989/fig9_graph --bag out/pfeffer1989/fig9_graph/bag
    copied_from: docs/experiments/torque_servo/graph/metrics.json
    note: node processes over DDS
  - folder: pfeffer1989/fig9_arm_graph
    command: python -m experiments.pfeffer1989.fig9_arm_graph --out docs/experiments/results/pfeffer1989/fig9_arm_graph
    copied_from: docs/experiments/torque_servo/full_arm/graph/metrics.json
    note: node processes over DDS

claims:
  - claim: "eq (22): ZOH of eqs (20)/(21) at T = 2 ms from Table II"
    paper_says: b1 0.043295, b0 0.041819, a1 −1.6546, a2 0.90196 (free)
    template: b1 {0:.6f}, b0 {1:.6f}, a1 {2:.6f}, a2 {3:.6f}; max residual of 8 coefficients {4:.2%}
    file: pfeffer1989/eq22/eq22.json
    ours:
      - rows[case=free,label=b1].ours
      - rows[case=free,label=b0].ours
      - rows[case=free,label=a1].ours
      - rows[case=free,label=a2].ours
      - key: rows[*].rel_residual
        agg: max
    differs: >-
      The largest residual is the constrained-case numerator (b1, b0 of eq (21)); its denominator agrees, so a
      static-gain factor differs from the paper's (not identified); the free case agrees closely
      (design_report.txt).

  - claim: "Fig 9(a): open loop, no response below"
    paper_says: 1.5 N m
    template: effective friction {0:.2f} N m (free link), {1:.2f} N m (locked)
    file: pfeffer1989/rig/metrics.json
    ours:
      - fig9.rows[link=free,case="open loop"].effective_friction_nm
      - fig9.rows[link=locked,case="open loop"].effective_friction_nm
    plot: docs/experiments/torque_servo/fig9_square_wave.png
    differs: >-
      Our response criterion asks for a settled swing of 10 % of the commanded one, not for any motion; the
      rig's stiction is set to the paper's 1.5 N m (torque_servo write-up).

  - claim: "Fig 9: effective-friction reduction, redesign (free link, 500 Hz)"
    paper_says: 97 %
    template: "{0:.1%} (effective friction {1:.3f} N m vs {2:.2f} N m open loop)"
    file: pfeffer1989/rig/metrics.json
    ours:
      - fig9.rows[link=free,case="redesign 500 Hz"].friction_reduction
      - fig9.rows[link=free,case="redesign 500 Hz"].effective_friction_nm
      - fig9.rows[link=free,case="open loop"].effective_friction_nm
    plot: docs/experiments/torque_servo/fig9_square_wave.png

  - claim: "Fig 9: effective-friction reduction, eq (23) as printed"
    paper_says: 97 %
    template: "{0:.1%}"
    file: pfeffer1989/rig/metrics.json
    ours:
      - fig9.rows[link=free,case="eq23 as printed"].friction_reduction
    plot: docs/experiments/torque_servo/fig9_square_wave.png
    differs: >-
      Eq (23) as printed has a dc loop gain too low for the rig (the chain of numbers in the torque_servo
      write-up), so friction is only partly cancelled.

  - claim: "Fig 9(c): 10-90 % rise, free link"
    paper_says: < 0.01 s
    template: redesign 500 Hz {0:.1f} ms, 1 kHz {1:.1f} ms; eq (23) as printed {2:.1f} ms
    file: pfeffer1989/rig/metrics.json
    ours:
      - key: fig9.rows[link=free,case="redesign 500 Hz"].rise_s
        scale: 1000
      - key: fig9.rows[link=free,case="redesign 1 kHz"].rise_s
        scale: 1000
      - key: fig9.rows[link=free,case="eq23 as printed"].rise_s
        scale: 1000
    plot: docs/experiments/torque_servo/fig9_square_wave.png

  - claim: "Fig 9(b): overshoot, free link"
    paper_says: 30 %
    template: redesign 500 Hz {0:.0%}, 1 kHz {1:.0%}; eq (23) as printed {2:.0%}
    file: pfeffer1989/rig/metrics.json
    ours:
      - fig9.rows[link=free,case="redesign 500 Hz"].overshoot
      - fig9.rows[link=free,case="redesign 1 kHz"].overshoot
      - fig9.rows[link=free,case="eq23 as printed"].overshoot
    plot: docs/experiments/torque_servo/fig9_square_wave.png
    differs: >-
      Our redesign places the poles for less overshoot; eq (23) as printed rings more on our rig, whose motor
      drag and delay the paper's eq (22) fit leaves out.

  - claim: "Fig 9(b): steady-state error, free link"
    paper_says: 7 %
    template: redesign 500 Hz {0:.2%}, 1 kHz {1:.2%}; eq (23) as printed {2:.1%}
    file: pfeffer1989/rig/metrics.json
    ours:
      - fig9.rows[link=free,case="redesign 500 Hz"].steady_state_error
      - fig9.rows[link=free,case="redesign 1 kHz"].steady_state_error
      - fig9.rows[link=free,case="eq23 as printed"].steady_state_error
    plot: docs/experiments/torque_servo/fig9_square_wave.png
    differs: >-
      The redesign has integral action; eq (23) as printed has a finite dc loop gain whose linear error plus
      the Coulomb share is what we measure (eq23_alternatives dc chain).

  - claim: "eq (23) as printed: predicted vs measured error (free link, ±1 N m)"
    paper_says: 7 %
    template: dc chain predicts {0:.1%} (linear {1:.1%} + Coulomb), measured {2:.1%}
    file: pfeffer1989/eq23_alternatives/results.json
    ours:
      - dc_chain.rig_predicted_sse_at_1nm
      - dc_chain.rig_linear_sse
      - alternatives[case="as printed (error path)"].steady_state_error
    plot: docs/experiments/torque_servo/fig9_square_wave.png
    differs: >-
      With k = 5 and the printed coefficients the loop gain on eq (19) plus motor drag cannot give 7 %; see
      the next row for the one misprint that can.

  - claim: "eq (23) alternatives: feedback path / feed-forward / k = 12"
    paper_says: 7 %
    template: "{0:.1%} / {1:.1%} / {2:.1%} (highest stable k {3:.1f})"
    file: pfeffer1989/eq23_alternatives/results.json
    ours:
      - alternatives[case="feedback path"].steady_state_error
      - alternatives[case="error path + feed-forward"].steady_state_error
      - alternatives[case="k = 12"].steady_state_error
      - max_stable_gain
    plot: docs/experiments/torque_servo/fig9_square_wave.png
    differs: None of these readings raises the dc loop gain enough; k = 12 limit-cycles.

  - claim: eq (23) one-character misprints (a2 = −0.046)
    paper_says: 7 %, 30 %, < 0.01 s
    template: >-
      {0} of {1} edits keep both loops stable, {2} reaches < 10 % linear error; a2 = −0.046: error {3:.1%},
      overshoot {4:.0%}, rise {5:.1f} ms, effective friction {6:.3f} N m (open loop {7:.2f} N m)
    file: pfeffer1989/eq23_alternatives/results.json
    ours:
      - key: misprint_scan[stable=true]
        agg: count
      - key: misprint_scan[*]
        agg: count
      - key: misprint_scan[stable=true,linear_sse<0.1]
        agg: count
      - alternatives[case="a2 = -0.046 (error path)"].steady_state_error
      - alternatives[case="a2 = -0.046 (error path)"].overshoot
      - key: alternatives[case="a2 = -0.046 (error path)"].rise_s
        scale: 1000
      - alternatives[case="a2 = -0.046 (error path)"].effective_friction_nm
      - key: fig9.rows[link=free,case="open loop"].effective_friction_nm
        file: pfeffer1989/rig/metrics.json
    plot: docs/experiments/torque_servo/fig9_square_wave.png
    differs: >-
      A hypothesis: the flipped sign fits the response but not the paper's "dc gains k and k_c both 5.0", so
      eq (23) as printed stays the `eq23_printed` preset.

  - claim: Fig 9 through the node graph (separate processes, lockstep)
    paper_says: 30 % overshoot, 7 % error
    template: >-
      redesign: overshoot {0:.0%}, error {1:.2%}, bag equals in-process probe: {2}; eq (23) as printed: error
      {3:.1%}
    file: pfeffer1989/fig9_graph/metrics.json
    ours:
      - rows[compensator="redesign 500 Hz",source="graph (separate processes)"].overshoot
      - rows[compensator="redesign 500 Hz",source="graph (separate processes)"].steady_state_error
      - run.bag_matches_probe_redesign
      - rows[compensator="eq (23) as printed",source="graph (separate processes)"].steady_state_error
    plot: docs/experiments/torque_servo/graph/fig9_graph.png

  - claim: Fig 9 on the full flexible PUMA, joint 3 through the graph
    paper_says: 7 % error, < 0.01 s
    template: rise {0:.1f} ms, overshoot {1:.0%}, error {2:.2%}
    file: pfeffer1989/fig9_arm_graph/metrics.json
    ours:
      - key: rows[source="graph (separate processes)"].rise_s
        scale: 1000
      - rows[source="graph (separate processes)"].overshoot
      - rows[source="graph (separate processes)"].steady_state_error
    plot: docs/experiments/torque_servo/full_arm/graph/fig9_arm_graph.png

  - claim: "Fig 10: tracking error, 1 Hz 0.1 rad, rig"
    paper_says: ≈ 14 % with torque feedback
    template: redesign 500 Hz {0:.1%}; eq (23) as printed {1:.1%}; no torque feedback {2:.1%}
    file: pfeffer1989/rig/metrics.json
    ours:
      - fig10.rows[case="redesign 500 Hz"].peak_error
      - fig10.rows[case="eq23 as printed"].peak_error
      - fig10.rows[case="no torque feedback"].peak_error
    plot: docs/experiments/torque_servo/fig10_tracking.png
    differs: >-
      Ours tracks better than the paper's hardware with either compensator: the simulated rig has only the
      modelled friction and sensor effects, no backlash or unmodelled drag.

  - claim: "Fig 10: tracking error, full arm, joint 3"
    paper_says: ≈ 14 % with torque feedback
    template: torque feedback 500 Hz {0:.1%}, 1 kHz {1:.1%}; no torque feedback {2:.1%}
    file: pfeffer1989/full_arm/metrics.json
    ours:
      - fig10[joint=3,case="torque feedback 500 Hz"].peak_error
      - fig10[joint=3,case="torque feedback 1 kHz"].peak_error
      - fig10[joint=3,case="no torque feedback"].peak_error
    plot: docs/experiments/torque_servo/full_arm/fig10_joint3.png
    differs: "As on the rig: the simulated drive's friction is the modelled Stribeck law only."
