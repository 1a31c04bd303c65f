"""Launch-free process API: start nodes as OS processes, wait until matched, stop them.

    with Graph(domain_id=42) as g:
        g.start("sim_plant", params={"mode": "lockstep"}, remaps={"/clock": "/sim/clock"})
        g.start("torque_servo")
        g.wait_for_nodes(["/sim_plant", "/torque_servo"], timeout=20)
        g.wait_for_topic("/actuator_command", publishers=1, subscribers=1, timeout=20)
        ...
    # every process the Graph started is stopped (SIGINT, then SIGTERM, then SIGKILL)

Only processes this object started are ever signalled. Each process's stdout and
stderr are streamed line by line to a callback (default: prefixed to stderr) and
kept in memory for inspection.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import threading
import time
from dataclasses import dataclass, field
from typing import Callable

import yaml

from . import dds_config, parent, plugins


class LaunchError(RuntimeError):
    """A node failed to start, died, or the graph did not match in time."""


@dataclass
class NodeProcess:
    name: str
    argv: list[str]
    popen: subprocess.Popen
    lines: list[str] = field(default_factory=list)
    _threads: list[threading.Thread] = field(default_factory=list)
    stopped: bool = False           # by Graph.stop: its exit is no failure of the graph

    @property
    def alive(self) -> bool:
        return self.popen.poll() is None

    @property
    def returncode(self) -> int | None:
        return self.popen.poll()

    def output(self) -> str:
        return "\n".join(self.lines)

    def signal(self, sig: int) -> None:
        if self.alive:
            self.popen.send_signal(sig)


def node_argv(executable: str, params: dict | None = None, remaps: dict | None = None,
              params_file: str | None = None, name: str | None = None, namespace: str | None = None,
              extra: list[str] | None = None) -> list[str]:
    """Command line running a node with this Python: a registered executable name, or any
    ``"module:function"`` entry point taking argv (e.g. an experiment's helper node)."""
    target = plugins.nodes().get(executable) or (executable if ":" in executable else None)
    if target is None:
        raise LaunchError(f"unknown node executable '{executable}' (known: {', '.join(sorted(plugins.nodes()))})")
    module, func = target.split(":")
    argv = [sys.executable, "-c", f"import sys; from {module} import {func} as m; sys.exit(m(sys.argv[1:]))"]
    argv += list(extra or [])
    ros = []
    for k, v in (params or {}).items():
        ros += ["-p", f"{k}:={yaml.safe_dump(v, default_flow_style=True).strip().removesuffix('...').strip()}"]
    for k, v in (remaps or {}).items():
        ros += ["-r", f"{k}:={v}"]
    if name:
        ros += ["-r", f"__node:={name}"]
    if namespace:
        ros += ["-r", f"__ns:={namespace}"]
    if params_file:
        ros += ["--params-file", str(params_file)]
    return argv + (["--ros-args"] + ros if ros else [])


class Graph:
    """A set of node processes on one DDS domain."""

    def __init__(self, domain_id: int, *, log: Callable[[str, str], None] | None = None,
                 env: dict | None = None, cwd: str | None = None):
        self.domain_id = dds_config.check_domain_id(domain_id)
        self.env = dds_config.child_env(domain_id, env)
        self.env.setdefault("PYTHONUNBUFFERED", "1")
        self.env[parent.ENV] = str(os.getpid())          # children end with this process (force_graph.parent)
        self.cwd = cwd
        self.log = log if log is not None else (lambda name, line: print(f"[{name}] {line}", file=sys.stderr))
        self.procs: list[NodeProcess] = []
        self._observer = None

    # ----- start -------------------------------------------------------------------------------
    def start(self, executable: str, *, label: str | None = None, **kw) -> NodeProcess:
        argv = node_argv(executable, **kw)
        return self.start_command(argv, label or kw.get("name") or executable)

    def start_command(self, argv: list[str], label: str) -> NodeProcess:
        popen = subprocess.Popen(argv, env=self.env, cwd=self.cwd, stdin=subprocess.DEVNULL,
                                 stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, bufsize=1,
                                 start_new_session=True)
        proc = NodeProcess(label, argv, popen)
        reader = threading.Thread(target=self._pump, args=(proc,), daemon=True)
        reader.start()
        proc._threads.append(reader)
        self.procs.append(proc)
        return proc

    def _pump(self, proc: NodeProcess) -> None:
        for line in proc.popen.stdout:
            line = line.rstrip("\n")
            proc.lines.append(line)
            try:
                self.log(proc.name, line)
            except Exception:
                pass

    # ----- wait --------------------------------------------------------------------------------
    @property
    def observer(self):
        if self._observer is None:
            from .graph import GraphObserver
            self._observer = GraphObserver(self.domain_id)
        return self._observer

    def check_alive(self) -> None:
        for p in self.procs:
            if not p.alive and not p.stopped:
                raise LaunchError(f"node '{p.name}' exited with status {p.returncode}:\n"
                                  + "\n".join(p.lines[-20:]))

    def wait(self, predicate: Callable[[], bool], timeout: float, what: str, poll_s: float = 0.02) -> None:
        """Poll ``predicate()`` every ``poll_s`` until true; LaunchError after ``timeout`` s or as soon
        as a started process has died (discovery state has no event to block on)."""
        deadline = time.monotonic() + timeout
        while not predicate():
            self.check_alive()
            if time.monotonic() > deadline:
                raise LaunchError(f"timed out after {timeout:.1f} s waiting for {what}")
            time.sleep(poll_s)

    def wait_for_nodes(self, fq_names: list[str], timeout: float = 20.0) -> None:
        want = set(fq_names)
        self.wait(lambda: want <= set(self.observer.nodes()), timeout, f"nodes {sorted(want)}")

    def wait_for_topic(self, topic: str, publishers: int = 1, subscribers: int = 0, timeout: float = 20.0) -> None:
        obs = self.observer
        self.wait(lambda: len(obs.publishers(topic)) >= publishers and len(obs.subscribers(topic)) >= subscribers,
                  timeout, f"{topic} with >= {publishers} publisher(s) and >= {subscribers} subscriber(s)")

    def wait_for_exit(self, proc: NodeProcess, timeout: float) -> int:
        try:
            return proc.popen.wait(timeout)
        except subprocess.TimeoutExpired:
            raise LaunchError(f"node '{proc.name}' still running after {timeout} s") from None

    # ----- stop --------------------------------------------------------------------------------
    def stop(self, proc: NodeProcess, timeout: float = 5.0) -> int:
        """SIGINT, then SIGTERM, then SIGKILL, waiting ``timeout`` s between steps."""
        proc.stopped = True
        for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGKILL):
            if not proc.alive:
                break
            proc.signal(sig)
            try:
                proc.popen.wait(timeout)
            except subprocess.TimeoutExpired:
                continue
        rc = proc.popen.wait()
        for t in proc._threads:
            t.join(timeout=2.0)
        return rc

    def stop_all(self, timeout: float = 5.0) -> dict[str, int]:
        codes = {}
        for proc in reversed(self.procs):
            codes[proc.name] = self.stop(proc, timeout)
        if self._observer is not None:
            self._observer.close()
            self._observer = None
        return codes

    def __enter__(self) -> "Graph":
        return self

    def __exit__(self, *exc) -> None:
        self.stop_all()


def fgraph_argv(*args: str) -> list[str]:
    """Command line running the ``fgraph`` CLI with this Python."""
    return [sys.executable, "-m", "force_graph.cli", *args]


def run_fgraph(args: list[str], domain_id: int, timeout: float = 30.0, input_env: dict | None = None
               ) -> subprocess.CompletedProcess:
    """Run ``fgraph ARGS`` to completion on ``domain_id``; returns the CompletedProcess (text)."""
    return subprocess.run(fgraph_argv(*args), env=dds_config.child_env(domain_id, input_env), text=True,
                          capture_output=True, timeout=timeout, stdin=subprocess.DEVNULL)
