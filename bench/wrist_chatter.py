"""Which torque-sensor imperfection makes the PUMA's wrist torque loops chatter?  (In process.)

    .venv/bin/python bench/wrist_chatter.py [--seconds 1.2]

The six-joint torque servo (``torque_servo.full_arm.arm_law``, 500 Hz) holds the arm's gravity
torque on the flexible PUMA of sim_plant (``experiments.pfeffer1989.full_arm.run_arm``, U applied
from t_k as in the lockstep graph), at the `fgraph up` start posture and at q_home, once per
torque-sensor model: the robot data's (each joint's sensor sized to its drive,
``robot_models.sized_torque_sensors``: 12-bit ADC, 2 mV noise, hysteresis 0.29 % of full scale),
Pfeffer's joint-3 sensor on every joint (the robot data before issue 31: 0.18 N m hysteresis,
0.013 N m noise), and the sized sensors with one imperfection removed at a time.  Per joint: the
share of periods with U at the +-10 V limit and the spread (std) of U after 0.4 s.  Never asserts.
"""
from __future__ import annotations

import argparse
import sys
from dataclasses import replace

import numpy as np

from experiments.pfeffer1989 import full_arm as xa
from robot_models import PUMA560_Q_TOOL_DOWN as Q_START
from robot_models import TorqueSensorParams, puma560_drives, sized_torque_sensors
from sim_plant.plant import Plant, PlantConfig
from torque_servo import full_arm as fa

PERIOD = 0.002
SIZED = sized_torque_sensors(puma560_drives())
SENSORS = {"robot data": SIZED, "joint 3's on all": TorqueSensorParams(),
           "no ADC quantisation": [replace(s, adc_bits=0) for s in SIZED],
           "no hysteresis": [replace(s, hysteresis=0.0) for s in SIZED],
           "no noise": [replace(s, noise_std=0.0) for s in SIZED], "ideal": TorqueSensorParams.ideal()}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--seconds", type=float, default=1.2)
    a = ap.parse_args(argv)
    n = int(round(a.seconds / PERIOD))
    skip = min(200, n // 3)
    print(f"{'sensor':20s} {'posture':8s} {'share of periods at +-10 V, joints 1-6':42s} U std [V], joints 1-6")
    for name, sensor in SENSORS.items():
        for label, q0 in (("start", np.asarray(Q_START, dtype=float)), ("q_home", fa.home_configuration())):
            tr = xa.run_arm(Plant(PlantConfig(seed=0, sensors=sensor)), q0, n, PERIOD, fa.arm_law(500.0),
                            lambda k, q, g, q0=q0: (g, q0), actuation_offset_s=0.0)
            sat = (np.abs(tr.u) >= 10.0 - 1e-9).mean(axis=0)
            print(f"{name:20s} {label:8s} {' '.join(f'{s:5.2f}' for s in sat):42s} "
                  f"{' '.join(f'{s:5.2f}' for s in tr.u[skip:].std(axis=0))}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
