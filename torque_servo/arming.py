"""Arming of the torque servo (issue 17, command authority): pure logic, no DDS.

- ``arm_token`` '' (default): armed at start; ``~/arm`` (std_srvs/SetBool) arms and disarms.
- ``arm_token`` set (from the launch configuration): disarmed at start (every answer exactly 0 V);
  ``~/arm true`` is refused with a message, ``~/arm false`` still disarms; only ``~/arm_with_token``
  (force_graph_msgs/srv/Arm) with that token arms.  A wrong token is counted
  (``rejected_arm_token`` in /diagnostics) and logged without the token.

The token is compared in constant time (``hmac.compare_digest``).  It keeps a commander that was
not configured for this arm from driving it by mistake; it is not authentication: the request
travels unencrypted over DDS, and the parameter is readable through the parameter services like
any other.  Authentication is DDS Security's job (docs/reliability.md).
"""
from __future__ import annotations

import hmac
from typing import Callable


class ArmGate:
    """Armed / disarmed state of a node's output; ``on_change()`` runs on every state change."""

    def __init__(self, token: str, diagnostics, log_warn: Callable[[str], None], on_change: Callable[[], None]):
        self._token = token.encode("utf-8")
        self.token_required = bool(token)
        self.armed = not self.token_required
        self._diag, self._warn, self._on_change = diagnostics, log_warn, on_change
        diagnostics.counters.setdefault("rejected_arm_token", 0)

    def _set(self, on: bool) -> str:
        if on != self.armed:
            self.armed = on
            self._on_change()
        return "armed" if on else "disarmed: 0 V"

    def set_bool(self, on: bool):
        """``~/arm`` (SetBool): disarming always works; arming only without a configured token."""
        if on and self.token_required:
            return False, "refused: this servo has an arm_token; arm it with ~/arm_with_token"
        return self._set(on)

    def with_token(self, token: str):
        """``~/arm_with_token`` (Arm): the configured token arms (any token if none is configured)."""
        if self.token_required and not hmac.compare_digest(token.encode("utf-8"), self._token):
            self._diag.count("rejected_arm_token")
            n = self._diag.counters["rejected_arm_token"]
            self._warn(f"refused ~/arm_with_token: wrong token ({n} refused so far)")
            return False, "refused: wrong token"
        return True, self._set(True) + ("" if self.token_required else " (no arm_token configured)")
