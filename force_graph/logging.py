"""Node logger: ROS-style lines on stderr and ``rcl_interfaces/msg/Log`` on ``/rosout``."""

from __future__ import annotations

import re
import sys
import threading
import time

from .clock import ns_to_stamp

LEVELS = {"DEBUG": 10, "INFO": 20, "WARN": 30, "WARNING": 30, "ERROR": 40, "FATAL": 50}
_NUMBER = re.compile(r"[-+]?\d[\d.e+-]*")


def throttle_key(level: str, text: str) -> str:
    """What a throttled line is one of: its level and text with the numbers taken out (``holding:
    coefficients 0.104 s old`` and ``... 0.092 s old`` are the same line, throttled together)."""
    return level + _NUMBER.sub("#", text[:80])


class Logger:
    def __init__(self, fq_node_name: str, level: str = "INFO"):
        if level.upper() not in LEVELS:
            raise ValueError(f"unknown log level '{level}' (use {', '.join(LEVELS)})")
        self.name = fq_node_name.lstrip("/").replace("/", ".")
        self.level = LEVELS[level.upper()]
        self._pub = None
        self._node = None
        self._last: dict[str, float] = {}
        self._lock = threading.Lock()
        self.counts = {k: 0 for k in ("DEBUG", "INFO", "WARN", "ERROR", "FATAL")}

    def attach(self, publisher, node) -> None:
        self._pub, self._node = publisher, node

    def detach(self) -> None:
        self._pub = None

    def log(self, level: str, text: str, throttle_s: float = 0.0) -> None:
        severity = LEVELS[level]
        if severity < self.level:
            return
        now = time.time()
        if throttle_s > 0:
            key = throttle_key(level, text)
            with self._lock:
                if now - self._last.get(key, -1e18) < throttle_s:
                    return
                self._last[key] = now
        self.counts[level] += 1
        print(f"[{level}] [{now:.9f}] [{self.name}]: {text}", file=sys.stderr, flush=True)
        pub = self._pub
        if pub is not None:
            try:
                log = pub.msg_type(level=severity, name=self.name, msg=text, file="", function="", line=0)
                ns_to_stamp(self._node.now_ns() if self._node else time.time_ns(), log.stamp)
                pub.publish(log)
            except Exception:  # logging must never raise into the caller
                pass

    def debug(self, text: str, throttle_s: float = 0.0) -> None:
        self.log("DEBUG", text, throttle_s)

    def info(self, text: str, throttle_s: float = 0.0) -> None:
        self.log("INFO", text, throttle_s)

    def warn(self, text: str, throttle_s: float = 0.0) -> None:
        self.log("WARN", text, throttle_s)

    warning = warn

    def error(self, text: str, throttle_s: float = 0.0) -> None:
        self.log("ERROR", text, throttle_s)

    def fatal(self, text: str, throttle_s: float = 0.0) -> None:
        self.log("FATAL", text, throttle_s)
