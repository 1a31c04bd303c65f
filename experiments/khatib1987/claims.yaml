# Khatib 1987 (docs/README.md#khatib1987): its claims in docs/reproduction.md, each
# citing the paper's equation or figure, and the producers of the results they read.
# Schema and key paths: experiments/report.py, experiments/common/keypath.py.
paper: Khatib 1987

producers:
  - folder: khatib1987/decoupling
    command: python -m experiments.khatib1987.decoupling --out docs/experiments/results/khatib1987/decoupling
  - folder: khatib1987/fig4
    command: python -m experiments.khatib1987.fig4 --out docs/experiments/results/khatib1987/fig4
  - folder: khatib1987/fig5
    command: python -m experiments.khatib1987.fig5 --out docs/experiments/results/khatib1987/fig5
  - folder: khatib1987/force_square_wave
    command: python -m experiments.khatib1987.force_square_wave --out docs/experiments/results/khatib1987/force_square_wave
    copied_from: out/khatib1987/force_square_wave/force_square_wave.json
    note: node processes over DDS
  - folder: khatib1987/impact
    command: python -m experiments.khatib1987.impact --out docs/experiments/results/khatib1987/impact
  - folder: khatib1987/inner_loop
    command: python -m experiments.khatib1987.inner_loop --out docs/experiments/results/khatib1987/inner_loop
  - folder: khatib1987/rates
    command: python -m experiments.khatib1987.rates --out docs/experiments/results/khatib1987/rates

claims:
  - claim: "force square wave through the whole graph: rise"
    paper_says: < 0.02 s
    template: >-
      graph {0:.1f} ms (max of 4 steps, the first included), {1:.1f} ms with the wrist's free-link loops; in
      process {2:.1f} / {3:.1f} ms
    file: khatib1987/force_square_wave/force_square_wave.json
    ours:
      - key: graph.rise_max_s
        scale: 1000
      - key: free_wrist.graph.rise_max_s
        scale: 1000
      - key: in_process.rise_max_s
        scale: 1000
      - key: free_wrist.in_process.rise_max_s
        scale: 1000
    differs: >-
      In contact the wrist joints 4 and 5 run their locked-link (feed-forward only) torque loops, which ended
      their bang-bang against the tip's stick friction; the force then rises about 2 ms slower than with their
      free-link loops, which meet the paper's 0.02 s but chatter (docs/experiments/khatib1987.md). Rise: the
      10-90 % crossings interpolated between the 200 Hz samples.

  - claim: "force square wave through the whole graph: steady error"
    paper_says: < 12 %
    template: graph {0:.1%} of the step (max); in process {1:.1%}
    file: khatib1987/force_square_wave/force_square_wave.json
    ours:
      - graph.steady_error_max
      - in_process.steady_error_max

  - claim: bounce-free impact at 4 in/s (eq 48)
    paper_says: no bounce up to 0.102 m/s
    template: "0.1 m/s: {0} contact losses with eq (48), {1} without; 0.2 m/s: {2} with, {3} without"
    file: khatib1987/impact/impact.json
    ours:
      - rows[impact_time_s=0.05].contact_losses_after_first_touch
      - rows[impact_time_s=0].contact_losses_after_first_touch
      - speed_sweep[impact_time_s=0.05,approach_speed_m_s=0.2].contact_losses_after_first_touch
      - speed_sweep[impact_time_s=0,approach_speed_m_s=0.2].contact_losses_after_first_touch

  - claim: "two-level rates: 200 Hz servo, 100 Hz dynamics (COSMOS)"
    paper_says: 200 / 100 Hz
    template: "200/100 Hz: force RMS {0:.2f} N, tracking RMS {1:.1f} mm; 1000/100 Hz: {2:.2f} N, {3:.1f} mm"
    file: khatib1987/rates/rates.json
    ours:
      - rows[servo_rate_hz=200,coefficient_rate_hz=100].force_rms_error_n
      - key: rows[servo_rate_hz=200,coefficient_rate_hz=100].tracking_rms_error_m
        scale: 1000
      - rows[servo_rate_hz=1000,coefficient_rate_hz=100].force_rms_error_n
      - key: rows[servo_rate_hz=1000,coefficient_rate_hz=100].tracking_rms_error_m
        scale: 1000

  - claim: torque inner loop needed (with Pfeffer 1989)
    paper_says: (qualitative)
    template: force RMS {0:.2f} N with the torque loop, {1:.2f} N without
    file: khatib1987/inner_loop/inner_loop.json
    ours:
      - rows[inner_loop=true].force_rms_error_n
      - rows[inner_loop=false].force_rms_error_n

  - claim: "Fig 4: redundant 3-link arm, joints stop only with Γ_s"
    paper_says: (qualitative)
    template: "|q̇(end)| {0:.3f} rad/s with k_vq = 0, {1:.1e} rad/s with k_vq = 10"
    file: khatib1987/fig4/fig4.json
    ours:
      - rows[k_vq=0].final_joint_speed
      - rows[k_vq=10].final_joint_speed

  - claim: "Fig 5: into and out of the singularity, two postures"
    paper_says: (qualitative)
    template: reaches x = {0:.3f} m; leaves with q2 = {1:+.3f} / {2:+.3f} rad by posture sign
    file: khatib1987/fig5/fig5.json
    ours:
      - rows[posture=1].x_at_singularity_m
      - rows[posture=1].final_q2_rad
      - rows[posture=-1].final_q2_rad

  - claim: "dynamic decoupling: 2 cm steps x/y/z at 5 configurations"
    paper_says: "\"nearly perfect\""
    template: "rigid 1 kHz: rise spread {0:.1%}; rigid 200/100 Hz: {1:.1%}; flexible + torque servo: {2:.0%}"
    file: khatib1987/decoupling/decoupling.json
    ours:
      - summary.rigid_1000.spread
      - summary.rigid_200.spread
      - summary.flexible_200.spread
    differs: >-
      The flexible arm behind the torque servo is not decoupled as well as the rigid model (rises 175-253 ms
      against the unit mass's 168 ms). Probes of the same 15 steps (decoupling.json flexible_probes): without
      link viscous friction the spread is 33 %, without any friction 31 %, with ideal torque sensors
      26 %, with the rotors in Λ 52 %; no single imperfection explains it, so it stays open (issue 31).
