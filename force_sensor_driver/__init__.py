"""Lord 15-50 force/torque sensor: emulated interrupt stream and sgtoft() driver.

Volpe & Khosla 1993, sec. 5.3, 5.5, 6.2 (Figs 3, 5, 6, 10; eqs 28-33).
Pure numpy; the ROS-side node (``node.py``) only wires these to topics.

Modules: :mod:`lord_calibration` (8x6 gauge matrix, units),
:mod:`lord_stream` (timing, gauges, ADC), :mod:`sgtoft` (driver),
:mod:`tool_weight` (eqs 28-33), :mod:`force_filter` (low-pass and its lag),
:mod:`decimation` (416 Hz / drop one in four).
"""

from .decimation import Decimator
from .force_filter import LowPass, LowPassConfig
from .lord_calibration import (ENGLISH_TO_SI, IN_LBF_NM, LBF_N, LordCalibration,
                               LordCalibrationConfig, build_calibration)
from .lord_stream import (GaugeSet, LordStream, LordStreamConfig, ScheduleStats,
                          TransportFaults, schedule_stats, transfer_schedule)
from .sgtoft import ALL_FLAGS, DriverResult, SgtoftConfig, SgtoftDriver
from .tool_weight import ToolWeightConfig, bias_torque_eq28_33, tool_weight_wrench

__all__ = [
    "ALL_FLAGS", "Decimator", "DriverResult", "ENGLISH_TO_SI", "GaugeSet", "IN_LBF_NM",
    "LBF_N", "LordCalibration", "LordCalibrationConfig", "LordStream", "LordStreamConfig",
    "LowPass", "LowPassConfig", "ScheduleStats", "SgtoftConfig", "SgtoftDriver",
    "ToolWeightConfig", "TransportFaults", "bias_torque_eq28_33", "build_calibration",
    "schedule_stats", "tool_weight_wrench", "transfer_schedule",
]
