"""force_graph.scheduling: SCHED_FIFO for a node's threads, all or nothing, and reported.

The FIFO checks run in a child process so the test process keeps the normal scheduler; they hold
on a machine that grants SCHED_FIFO (CAP_SYS_NICE, as CI's) and on one that refuses it."""
import json
import os
import resource
import shutil
import subprocess
import sys

import pytest

from force_graph import dds_config, scheduling

CHILD = r"""
import json, os, sys, threading
from force_graph import scheduling
ev = threading.Event()
t = threading.Thread(target=ev.wait, daemon=True)      # a thread that exists before apply()
t.start()
granted, text = scheduling.apply(int(sys.argv[1]))
policies = {tid: os.sched_getscheduler(int(tid)) for tid in os.listdir("/proc/self/task")}
scheduling.freeze_heap()
import gc
main = [os.sched_getscheduler(0), os.sched_getparam(0).sched_priority]
print(json.dumps({"granted": granted, "text": text, "current": main, "fifo": os.SCHED_FIFO,
                  "policies": sorted(policies.values()), "frozen": gc.get_freeze_count()}))
ev.set()
"""


def _child(priority: int, unprivileged: bool = False) -> dict:
    argv = [sys.executable, "-c", CHILD, str(priority)]
    if unprivileged and os.geteuid() == 0:       # root: drop CAP_SYS_NICE from what the child may hold
        argv = [shutil.which("setpriv"), "--bounding-set", "-sys_nice", *argv]
    out = subprocess.run(argv, capture_output=True, text=True, timeout=60, preexec_fn=(lambda: resource.setrlimit(
        resource.RLIMIT_RTPRIO, (0, 0))) if unprivileged else None)
    assert out.returncode == 0, out.stderr
    return json.loads(out.stdout)


def test_zero_leaves_the_normal_scheduler_and_out_of_range_is_refused():
    assert scheduling.apply(0) == (True, scheduling.NORMAL)
    assert os.sched_getscheduler(0) == os.SCHED_OTHER
    for bad in (-1, 100):
        with pytest.raises(ValueError, match="realtime_priority"):
            scheduling.apply(bad)


def test_fifo_reaches_every_thread_or_none_and_says_which():
    r = _child(7)
    assert len(r["policies"]) >= 2                          # the main thread and the one started first
    if r["granted"]:
        assert r["text"] == "SCHED_FIFO 7" and r["current"] == [r["fifo"], 7]
        assert set(r["policies"]) == {r["fifo"]}
    else:                                                   # refused: no half-real-time process
        assert r["text"].startswith("SCHED_OTHER (SCHED_FIFO 7 refused") and r["current"][0] != r["fifo"]
        assert r["fifo"] not in r["policies"]
    assert r["frozen"] > 1000                               # the start-up heap left the collector's scans


def test_without_the_privilege_every_thread_stays_normal_and_the_refusal_says_why():
    r = _child(7, unprivileged=True)
    assert not r["granted"] and r["current"][0] != r["fifo"] and r["fifo"] not in r["policies"]
    assert r["text"].startswith("SCHED_OTHER (SCHED_FIFO 7 refused: Operation not permitted"), r["text"]


def test_a_node_reports_its_scheduling_in_diagnostics(domain_id):
    code = ("import json, sys; from force_graph.node import Node\n"
            "with Node('sched_probe', parameter_overrides={'realtime_priority': 5}) as n:\n"
            "    print(json.dumps([n.scheduling, n.diagnostics.values['scheduling']]))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60,
                         env=dds_config.child_env(domain_id))
    assert out.returncode == 0, out.stderr
    text, reported = json.loads(out.stdout.strip().splitlines()[-1])
    assert text == reported
    assert text == "SCHED_FIFO 5" or text.startswith("SCHED_OTHER (SCHED_FIFO 5 refused"), text
    assert text == "SCHED_FIFO 5" or "realtime_priority 5: running SCHED_OTHER" in out.stderr   # warned
