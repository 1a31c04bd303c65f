"""Lord 15-50 emulation -> sgtoft() driver: a known wrench comes back within the ~0.1 N noise."""
import numpy as np

from force_sensor_driver import LordStream, LordStreamConfig, SgtoftConfig, SgtoftDriver

stream = LordStream(LordStreamConfig(seed=1))
driver = SgtoftDriver(SgtoftConfig.from_calibration(stream.calibration, compensate_tool=False))
truth = np.array([3.0, -2.0, -12.0, 0.1, 0.05, -0.02])     # [N, N, N, N.m, N.m, N.m] in ft_sensor
results = []
for k in range(200):
    result = driver.process_set(stream.acquire(np.zeros(6) if k < 40 else truth), r_world_sensor=np.eye(3))
    if k >= 40 and result.valid:
        results.append(result.wrench)
err = np.mean(results, axis=0) - truth
print("mean error over", len(results), "sets:", np.round(err, 4), "(N, N.m)")
