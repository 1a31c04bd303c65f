"""The driver's work on one delivered set (pure): sgtoft() with the pose it needs, flags, the tare
rules, decimation -- what the force_sensor_driver node publishes, without DDS."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from force_graph.clock import ns_to_stamp
from force_sensor_driver import sgtoft
from force_sensor_driver.acquisition import Acquisition
from force_sensor_driver.decimation import parse_decimation
from force_sensor_driver.force_filter import LowPassConfig
from force_sensor_driver.lord_stream import LordStream, LordStreamConfig, TransportFaults
from force_sensor_driver.sgtoft import SgtoftConfig, SgtoftDriver
from force_sensor_driver.tool_weight import ToolWeightConfig

FLAG_OVERLOAD, FLAG_SEQUENCE_GAP, FLAG_DUPLICATE, FLAG_INVALID_INPUT = 1, 2, 4, 8  # StrainGauges.msg
FLAG_BITS = {sgtoft.OVERLOAD: FLAG_OVERLOAD, sgtoft.SEQUENCE_GAP: FLAG_SEQUENCE_GAP, sgtoft.NAN: FLAG_INVALID_INPUT,
             sgtoft.DUPLICATE: FLAG_DUPLICATE, sgtoft.OUT_OF_ORDER: FLAG_DUPLICATE}
NAN8 = np.full(8, np.nan)


@dataclass
class SetResult:
    """One set: the StrainGauges fields, and the wrench to publish (None: none for this set)."""

    flags: int
    gauges: list
    transfer_offset: list
    wrench: np.ndarray | None
    counts: list                      # diagnostics keys to count


class DriverStage:
    """sgtoft() per set with the output frame's pose arguments; decimation; the tare rules
    (a request while taring is ignored, one while the output force exceeds ``tare_max_force`` is
    refused: a tare in contact would zero a real force)."""

    def __init__(self, driver, decimator, out_frame: str, compensate: bool, tip_offset: float,
                 tare_max_force: float):
        self.driver, self.decimator, self.out_frame, self.compensate = driver, decimator, out_frame, compensate
        self.tip = np.array([0.0, 0.0, -tip_offset])  # sensor origin seen from tool0, tool0 axes [m]
        self.tare_max_force, self.last_force = tare_max_force, 0.0
        self.need_pose = compensate or out_frame == "base_link"

    def tare_request(self) -> tuple[bool, str, str]:
        """(accepted, message, diagnostics key of a refusal or '')."""
        if self.driver.taring:
            return False, "a tare is running", "tare_ignored_busy"
        if self.tare_max_force and self.last_force > self.tare_max_force:
            return False, (f"the sensor reads {self.last_force:.2f} N > tare_max_force {self.tare_max_force:g} N "
                           "(a tare in contact zeroes a real force)"), "tare_refused_contact"
        self.driver.tare()
        return True, f"taring over {self.driver.cfg.tare_sets} sets", ""

    def process(self, gset, bad: str | None, pose) -> SetResult:
        """Volpe & Khosla 1993 sec. 6.2: bias, calibration, SI, tool weight (eqs 28-33), frame."""
        kw = {}
        if pose is not None:
            r, p = pose
            kw = dict(r_world_sensor=r if self.compensate else None,
                      r_out_sensor=r if self.out_frame == "base_link" else None,
                      p_out_sensor=p if self.out_frame == "base_link" else None)
        if self.out_frame == "tool0":
            kw["p_out_sensor"] = self.tip
        res = self.driver.process(NAN8 if bad else gset.counts, gset.seq, stamp_s=gset.stamp_s,
                                  overload=gset.overload, **kw)
        counts = list(res.flags) + (["invalid_input", bad] if bad else [])
        out = SetResult(flags=sum({FLAG_BITS.get(n, 0) for n in res.flags}),
                        gauges=[0] * 8 if bad else gset.counts.tolist(),
                        transfer_offset=(gset.transfer_times_s - gset.transfer_times_s[0]).tolist(),
                        wrench=None, counts=counts)
        if not res.valid:
            return out
        if self.need_pose and pose is None:
            counts.append("no_orientation")  # (the driver counts it when it needs the orientation itself)
            return out
        self.last_force = float(np.linalg.norm(res.wrench[:3]))
        if not self.decimator.keeps(gset.seq):
            counts.append("decimated")
            return out
        out.wrench = res.wrench
        counts.append("wrenches_published")
        return out


def wrench_msg(msg, stamp_ns: int, frame: str, w: np.ndarray):
    """Fill a geometry_msgs/WrenchStamped: force [N], torque [N m] in ``frame``, stamped ``stamp_ns``."""
    ns_to_stamp(stamp_ns, msg.header.stamp)
    msg.header.frame_id = frame
    f, t = msg.wrench.force, msg.wrench.torque
    f.x, f.y, f.z, t.x, t.y, t.z = (float(v) for v in w)
    return msg


def stream_config(p) -> LordStreamConfig:
    """The emulated sensor's timing and noise from the node's parameters ``p``."""
    kw = dict(noise_force_n=p.noise_force, seed=p.seed)
    return (LordStreamConfig.modern(p.set_rate or 1000.0, **kw) if p.preset == "modern"
            else LordStreamConfig(set_rate_hz=p.set_rate or 416.0, **kw))


def build(p, sim: bool, diagnostics, gravity_world, defer_ns: int):
    """(acquisition, driver stage, stream config) from the node's parameters ``p``
    (``force_sensor_driver/parameters.yaml``)."""
    cfg = stream_config(p)
    stream = LordStream(cfg)
    acq = Acquisition(stream, TransportFaults(p.fault_drop, p.fault_duplicate, seed=p.seed + 1), sim,
                      int(1e9 * p.input_timeout), defer_ns, diagnostics, preroll_sets=p.tare_sets)
    driver = SgtoftDriver(SgtoftConfig.from_calibration(
        stream.calibration, tare_sets=p.tare_sets, auto_tare=False, compensate_tool=p.compensate_tool,
        tool=ToolWeightConfig(p.tool_mass, p.tool_com_offset), gravity_world=tuple(gravity_world),
        gap_invalidates=p.gap_invalidates, lowpass=LowPassConfig(p.lowpass_order, p.lowpass_cutoff, cfg.period_s)))
    stage = DriverStage(driver, parse_decimation(p.decimation), p.output_frame, p.compensate_tool,
                        p.tool_tip_offset, p.tare_max_force)
    return acq, stage, cfg
