"""opspace_controller's side of the lockstep contract (``opspace_controller.lockstep``): each
joint_states sample t_k is answered once, in order, when its inputs are in or its wait ran out."""
from __future__ import annotations

import time


class LockstepServo:
    """Mixin of OpspaceControllerNode: ``_pending`` holds (t_k, q, qd, due, coefficient stamp,
    arrival [s, monotonic]) per sample; ``_answer`` runs the servo on due samples, the held command
    on the others."""

    def _answer(self, poll: bool = False) -> None:
        """Lockstep: answer pending samples in order, each once its inputs are in (or too late)."""
        D = int(round(self.p.lockstep_wrench_delay * 1e9))
        while self._pending:
            s, q, qd, due, cstamp, arrived = self._pending[0]
            if due:
                self._run_schedule(s)                                   # a task spec due at s decides need_w
                need_c = self.sub_c.publisher_count > 0 and cstamp not in self.coeffs
                w_on = s >= self._wrench_from                           # before: no wrench used (tare)
                need_w = ((self._force_task or s <= self._force_until) and w_on and self.sub_w.publisher_count > 0
                          and not self.wrenches.ready(s, D))
                if need_c or need_w:
                    what, at = (("coefficients", cstamp) if need_c else
                                (f"wrench acquired after t-{self.p.lockstep_wrench_delay:g} s", s))
                    if not (poll and time.monotonic() - arrived > self.p.lockstep_wait):
                        self.diagnostics.waiting(what, at)
                        return
                    self.diagnostics.count("lockstep_wait_timeouts")
                    self.get_logger().warn(
                        f"t={s * 1e-9:.4f} s: no {what} (t={at * 1e-9:.4f} s) after {self.p.lockstep_wait:g} s, "
                        "using the latest"
                        + ("" if need_c else " (lockstep_wrench_delay must exceed how old the sensor driver's "
                           "newest wrench can be at a plant sample: its set gaps after decimation plus "
                           "the 8th-transfer delay)"), throttle_s=1.0)
                c = (cstamp, self.coeffs[cstamp]) if cstamp in self.coeffs else self._latest_coeffs()
                self._step(s, q, qd, c, (self.wrenches.pick(s, D) or self.wrenches.latest()) if w_on else None)
            elif self._tau is not None:
                self._publish_cmd(s, self._tau[1], self._tau[2])
            self._pending.popleft()
        self.diagnostics.waiting(None)
