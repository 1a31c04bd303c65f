"""torque_servo: the joint-torque inner loop of Pfeffer, Khatib & Hake (IEEE T-RA 1989).

Modules (one paper concept each):

- ``actuator_model``: Table II parameters and the continuous models, eqs (19)-(21).
- ``design``: ZOH discretisation (eq 22), the paper's compensators (eq 23), closed-loop
  analysis and a pole-placement redesign tool. ``python -m torque_servo.design``.
- ``compensator``: a discrete compensator with anti-windup and saturation.
- ``servo_law``: the per-joint torque servo law called once per control period.
- ``watchdog``: command / sensor staleness logic and the ramp to zero torque.
- ``presets``: ready-made ``ServoConfig`` s: eq (23) as printed, and our redesign at 500 Hz,
  1 kHz and 2 kHz.
- ``experiments``: Fig 9 / Fig 10 reproductions against ``sim_plant.rig``.

All modules are pure numpy/scipy; no middleware code.
"""
