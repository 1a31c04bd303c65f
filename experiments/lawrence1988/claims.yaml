# Lawrence 1988 (docs/README.md#lawrence1988): its claims in docs/reproduction.md, each
# citing the paper's equation or figure, and the producers of the results they read.
# Schema and key paths: experiments/report.py, experiments/common/keypath.py.
paper: Lawrence 1988

producers:
  - folder: lawrence1988/fig2_2
    command: python -m experiments.lawrence1988.fig2_2 --out docs/experiments/results/lawrence1988/fig2_2
  - folder: lawrence1988/impedance_limits
    command: python -m experiments.lawrence1988.impedance_limits --out docs/experiments/results/lawrence1988/impedance_limits
  - folder: lawrence1988/design_gear
    command: python -m experiments.lawrence1988.design_gear --out docs/experiments/results/lawrence1988/design_gear
  - folder: lawrence1988/verify_joint
    command: python -m experiments.lawrence1988.verify_joint --out docs/experiments/results/lawrence1988/verify_joint
    copied_from: out/lawrence1988/verify_joint/verify_joint.json
    note: about 60 s
  - folder: lawrence1988/verify_cartesian
    command: python -m experiments.lawrence1988.verify_cartesian --out docs/experiments/results/lawrence1988/verify_cartesian
    copied_from: out/lawrence1988/verify_cartesian/verify_cartesian.json
    note: about 30 s

claims:
  - claim: l(λ) at 2× the linear limit (Fig 2-2)
    paper_says: "0.61"
    template: "{0:.4f}"
    file: lawrence1988/fig2_2/fig2_2.json
    ours:
      - check.l(2 tau_o)
    plot: docs/experiments/lawrence1988/fig2_2.png

  - claim: l(λ) at 5× the linear limit (Fig 2-2)
    paper_says: "0.25"
    template: "{0:.4f}"
    file: lawrence1988/fig2_2/fig2_2.json
    ours:
      - check.l(5 tau_o)
    plot: docs/experiments/lawrence1988/fig2_2.png

  - claim: achievable impedance (3-5) in simulation, rigid joint 3
    paper_says: (analysis only)
    template: "|Z| within {0:.1%} of (3-5) at the measured amplitude in all {1} runs"
    file: lawrence1988/verify_joint/verify_joint.json
    ours:
      - key: rows[case=rigid].err_at_a
        agg: maxabs
      - key: rows[case=rigid]
        agg: count
    plot: docs/experiments/lawrence1988/verify_joint.png
    differs: >-
      The paper has no simulation; the describing function fails where the figure's low-frequency and
      flexible-shaft panels show (weak filtering, shaft mode).

  - claim: achievable impedance in simulation, Cartesian x, linear and mid amplitude
    paper_says: (analysis only)
    template: max |error| {0:.1%} (d = 150 N), {1:.1%} (d = 600 N); {2:.0%} at d = 1200 N, 1 Hz
    file: lawrence1988/verify_cartesian/verify_cartesian.json
    ours:
      - key: rows[d=150].err
        agg: maxabs
      - key: rows[d=600].err
        agg: maxabs
      - rows[d=1200,f_hz=1].err
    plot: docs/experiments/lawrence1988/verify_cartesian.png
    differs: At d = 1200 N the joints move over a radian and the linearisation (4-8) no longer holds.

  - claim: keep-it-linear bound (3-4), joint 3, Z_c k 2000 b 40
    paper_says: (analysis only)
    template: d_max {0:.1f} N m at the lowest frequency, minimum {1:.1f} N m
    file: lawrence1988/impedance_limits/impedance_limits.json
    ours:
      - d_max[0]
      - key: d_max[*]
        agg: min
    plot: docs/experiments/lawrence1988/envelope.png
