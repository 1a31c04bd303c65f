"""A parent killed outright (SIGKILL, a CI timeout) takes its graph with it: no orphaned node keeps
publishing on the domain the next test may pick (force_graph.parent)."""
import os
import signal
import subprocess
import sys
import time

from force_graph import dds_config

SCRIPT = """
import sys, time
from force_graph.launch import Graph
g = Graph(int(sys.argv[1]), log=lambda n, l: None)
p = g.start("torque_servo", params={"mode": "realtime"})
g.wait_for_topic("/actuator_command", publishers=1, subscribers=0, timeout=60)
print(p.popen.pid, flush=True)
time.sleep(600)       # stands for a long run; the test SIGKILLs this process
"""


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    with open(f"/proc/{pid}/stat") as f:             # a zombie is gone for DDS
        return f.read().split(")")[-1].split()[0] != "Z"


def test_nodes_end_when_their_launcher_is_sigkilled(domain_id):
    parent = subprocess.Popen([sys.executable, "-c", SCRIPT, str(domain_id)], env=dds_config.child_env(domain_id),
                              stdout=subprocess.PIPE, text=True)
    try:
        child = int(parent.stdout.readline())
        assert _alive(child)
        parent.send_signal(signal.SIGKILL)
        parent.wait(10)
        deadline = time.monotonic() + 20
        while _alive(child) and time.monotonic() < deadline:
            time.sleep(0.05)                          # polling a condition with a deadline
        assert not _alive(child), "the node outlived its killed launcher"
    finally:
        if parent.poll() is None:
            parent.kill()
