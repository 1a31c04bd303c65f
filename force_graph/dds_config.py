"""The project's Cyclone DDS configuration and domain id selection.

DDS traffic stays on this machine by default: unless the user has set
``CYCLONEDDS_URI`` the shipped loopback-only ``cyclonedds.xml`` is applied
before any participant is created (Cyclone reads the variable when a domain
is first created in the process).
"""

from __future__ import annotations

import contextlib
import fcntl
import os
import tempfile
from importlib import resources
from pathlib import Path

ENV_URI = "CYCLONEDDS_URI"
ENV_DOMAIN = "ROS_DOMAIN_ID"
MAX_DOMAIN_ID = 232
"""Largest domain id whose RTPS port numbers stay below 65535 with the default port mapping."""


def config_path() -> Path:
    return Path(str(resources.files("force_graph") / "cyclonedds.xml"))


def config_uri() -> str:
    return "file://" + str(config_path())


def ensure_config() -> str:
    """Apply the loopback configuration unless the user chose one; return the URI in force."""
    uri = os.environ.get(ENV_URI)
    if not uri:
        uri = config_uri()
        os.environ[ENV_URI] = uri
    return uri


def child_env(domain_id: int | None = None, base: dict | None = None) -> dict:
    """Environment for a child process: same DDS configuration, optional domain id."""
    env = dict(os.environ if base is None else base)
    env.setdefault(ENV_URI, config_uri())
    if not env[ENV_URI]:
        env[ENV_URI] = config_uri()
    if domain_id is not None:
        env[ENV_DOMAIN] = str(domain_id)
    return env


def default_domain_id() -> int:
    """``ROS_DOMAIN_ID`` or 0, validated like rcl does."""
    raw = os.environ.get(ENV_DOMAIN, "").strip()
    if not raw:
        return 0
    try:
        value = int(raw)
    except ValueError:
        raise ValueError(f"{ENV_DOMAIN}='{raw}' is not an integer") from None
    check_domain_id(value)
    return value


def check_domain_id(value: int) -> int:
    if not 0 <= int(value) <= MAX_DOMAIN_ID:
        raise ValueError(f"domain id {value} outside 0..{MAX_DOMAIN_ID}")
    return int(value)


_held: dict[int, int] = {}          # reserved domain -> its lock file's descriptor


def reserve_domain(domain: int) -> bool:
    """Hold domain ``domain`` for this process: an exclusive lock on a file of the machine's temporary
    folder, so that concurrent runs (tests, demos, benches of two checkouts or users) never share a
    domain.  False when another process holds it.  Released by ``release_domain`` or the exit."""
    if domain in _held:
        return False
    path = os.path.join(tempfile.gettempdir(), f"force_graph-domain-{domain}.lock")
    try:
        fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o666)
    except OSError:                      # another user's lock file we may not open: theirs
        return False
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        os.close(fd)
        return False
    with contextlib.suppress(OSError):
        os.fchmod(fd, 0o666)             # a later run of another user may take it once we are done
    _held[domain] = fd
    return True


def release_domain(domain: int) -> None:
    fd = _held.pop(domain, None)
    if fd is not None:
        os.close(fd)


def free_domain_id(first: int, count: int) -> int:
    """``ROS_DOMAIN_ID`` when set, else a domain of first..first+count-1 no other process on this machine
    holds, from a pid-dependent start, reserved until the process exits."""
    if os.environ.get(ENV_DOMAIN, "").strip():
        return default_domain_id()
    for j in range(count):
        domain = first + (os.getpid() + j) % count
        if reserve_domain(domain):
            return domain
    raise RuntimeError(f"every domain of {first}..{first + count - 1} is in use on this machine")
