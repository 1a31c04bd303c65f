"""Where force_sensor_driver's sets get the sensor's pose (ft_sensor in base_link, for the tool-weight
compensation and the output frame), one object per clock.

- :class:`LatestPose` (system time): the newest joint state, taken when sets are delivered (no decode
  and no forward kinematics per 500 Hz state); the first known orientation runs the start-up tare.
  Between deliveries the node sleeps until the next set's 8th transfer is in (at most MAX_WAKE_GAP).
- :class:`PoseByStamp` (sim time): every joint state, each set waiting for the pose of its own stamp
  (acquisition.PoseGate), so every run uses the same poses; the start-up tare runs at the first set
  with a known orientation.  A true wrench a deferred set waits for delivers it at once.
"""
from __future__ import annotations

from force_graph.clock import stamp_to_ns
from force_sensor_driver.acquisition import PoseGate

MAX_WAKE_GAP = 0.02  # system time: longest sleep between deliveries [s] (8 set periods)


class LatestPose:
    by_stamp = False

    def __init__(self, driver, need_pose: bool, states):
        self.driver, self.need_pose, self.states, self.pose = driver, need_pose, states, None

    def wrench_key(self, msg) -> int:
        """A true wrench is keyed by when it was written (DDS source time) [ns]."""
        return int(msg.sample_info.source_timestamp)

    def add(self, stamp_ns: int, pose) -> bool:
        """A joint state's pose; False: nothing to deliver now."""
        if self.pose is None:
            self.driver.tare()  # start-up tare: first moment the tool-weight orientation is known
        self.pose = pose
        return False

    def sets(self, sets: list) -> list:
        """[(gset, bad, stamp_ns, pose)] of the sets delivered now."""
        if sets or self.pose is None:
            self.states.poll()
        return [(gset, bad, stamp, self.pose) for gset, bad, stamp in sets]

    def wake(self, timer, next_delivery_ns: int | None, now_ns: int) -> None:
        if next_delivery_ns is not None:                  # (a clock step never parks the sensor for long)
            timer.next_in(min((next_delivery_ns - now_ns) * 1e-9, MAX_WAKE_GAP))


class PoseByStamp:
    by_stamp = True

    def __init__(self, driver, need_pose: bool, states=None):
        self.driver, self.need_pose, self.pose = driver, need_pose, None
        self.gate = PoseGate(need_pose)

    def wrench_key(self, msg) -> int:
        """A true wrench is keyed by its header stamp [ns]."""
        return stamp_to_ns(msg.header.stamp)

    def add(self, stamp_ns: int, pose) -> bool:
        self.gate.poses.add(stamp_ns, pose)
        return True                                        # a set may have waited for exactly this pose

    def sets(self, sets: list) -> list:
        out = []
        for gset, bad, stamp, pose, first in self.gate.sets(sets):
            self.pose = pose if self.need_pose else self.pose
            if first:
                self.driver.tare()             # start-up tare at the first set with a known orientation
            out.append((gset, bad, stamp, self.pose))
        return out

    def wake(self, timer, next_delivery_ns, now_ns) -> None:
        """Sim time: the node looks at each poll period and at each input."""
