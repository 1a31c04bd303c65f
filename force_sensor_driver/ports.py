"""force_sensor_driver's ports around its law: the true wrench it reads, the gauges and wrench it
publishes, the tare topic and service, and its /diagnostics status."""
from __future__ import annotations

import numpy as np

from force_graph import qos
from force_graph.clock import ns_to_stamp
from force_graph.services import add_trigger
from force_sensor_driver.stage import wrench_msg


def true_wrench(msg, frame: str) -> tuple[np.ndarray, str | None]:
    """/sim/wrench -> (fx fy fz tx ty tz, refusal or None): a wrong frame or a non-finite value."""
    f, t = msg.wrench.force, msg.wrench.torque
    w = np.array([f.x, f.y, f.z, t.x, t.y, t.z])
    return w, ("unknown_frame" if msg.header.frame_id != frame else "nan_input" if not np.all(np.isfinite(w))
               else None)


def add_tare(node, stage) -> None:
    """``~/tare`` as a topic (std_msgs/Empty) and a service (std_srvs/Trigger), the same rules
    (``DriverStage.tare_request``): counted, a refusal in contact logged."""
    d = node.diagnostics
    for key in ("tare_requests", "tare_ignored_busy", "tare_refused_contact"):
        d.count(key, 0)

    def request() -> tuple[bool, str]:
        d.count("tare_requests")
        ok, why, key = stage.tare_request()
        if key:
            d.count(key)
            if key == "tare_refused_contact":
                node.get_logger().warn(f"tare refused: {why}", throttle_s=1.0)
        return ok, why
    node.create_subscription("std_msgs/msg/Empty", "~/tare", lambda _msg: request())
    add_trigger(node, "~/tare", request)


class SensorOutputs:
    """/ft_sensor/gauges (every set, frame ``in_frame``) and /ft_sensor/wrench (SI, valid kept sets,
    frame ``out_frame``), stamped with the set's acquisition time."""

    def __init__(self, node, in_frame: str, out_frame: str):
        self.gauges = node.create_publisher("force_graph_msgs/msg/StrainGauges", "/ft_sensor/gauges", qos.SENSOR_DATA)
        self.wrench = node.create_publisher("geometry_msgs/msg/WrenchStamped", "/ft_sensor/wrench", qos.SENSOR_DATA)
        self.in_frame, self.out_frame, self.diag = in_frame, out_frame, node.diagnostics

    def publish(self, gset, r, stamp_ns: int) -> None:
        """One processed set ``r`` (DriverStage.process) of raw set ``gset``."""
        for key in r.counts:
            self.diag.count(key)
        msg = self.gauges.msg_type(sequence=gset.seq % 2**32, flags=r.flags, gauges=r.gauges,
                                   transfer_offset=r.transfer_offset)
        ns_to_stamp(stamp_ns, msg.header.stamp)
        msg.header.frame_id = self.in_frame
        self.gauges.publish(msg)
        if r.wrench is not None:
            self.wrench.publish(wrench_msg(self.wrench.msg_type(), stamp_ns, self.out_frame, r.wrench))


def status(d, acq, driver, no_pose: bool, cpu_per_set_us: float) -> None:
    """/diagnostics: sets, taring, CPU per set; WARN without a valid true wrench or orientation."""
    d.values.update(sets=str(driver.counters["sets"]), taring=str(driver.taring),
                    cpu_per_set_us=f"{cpu_per_set_us:.2f}")
    if acq.bad or no_pose:
        d.status(1, f"no valid true wrench ({acq.bad})" if acq.bad else "no joint state yet")
    else:
        d.status(0, "taring" if driver.taring else "ok")
