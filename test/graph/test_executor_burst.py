"""A burst of 10 000 samples into a node process, both executors: none lost, in order, every
callback on the spinning (main) thread, and the node stops on SIGINT while idle.  Real processes,
real DDS (reliable, KEEP_ALL), no timing asserted.  (With the listener path Cyclone's receive
thread runs the Python listener, acknowledgements lag, and the writer's KEEP_ALL history fills:
a write then blocks past max_blocking_time and returns TIMEOUT, which the publisher retries.)"""

import json
import signal
import sys
import textwrap

import pytest

from force_graph import qos
from force_graph.launch import Graph
from force_graph.node import ENV_EXECUTOR, Node

N = 10_000
WRENCH = "geometry_msgs/msg/WrenchStamped"
TOPIC = "/exec/burst"

SUB = textwrap.dedent(f"""
    import json, sys, threading
    from force_graph import qos
    from force_graph.node import Node, main_wrapper

    class BurstSub(Node):
        def __init__(self, args):
            super().__init__("burst_sub", args=args)
            self.seqs, self.threads = [], set()
            self.create_subscription("{WRENCH}", "{TOPIC}", self.on_msg, qos.DEFAULT.replace(history=qos.KEEP_ALL))

        def on_msg(self, m):
            self.seqs.append(int(m.wrench.force.x))
            self.threads.add(threading.get_ident())
            if len(self.seqs) == {N}:
                print(json.dumps({{"n": len(self.seqs), "in_order": self.seqs == sorted(set(self.seqs)),
                                  "executor": self.executor,
                                  "main_thread_only": self.threads == {{threading.main_thread().ident}}}}),
                      flush=True)

    sys.exit(main_wrapper(BurstSub, sys.argv[1:]))
""")


@pytest.mark.parametrize("executor", ["waitset", "listener", None])
def test_burst_of_10000_into_a_node_process_loses_nothing(domain_id, executor):
    env = {ENV_EXECUTOR: executor} if executor else {}
    with Graph(domain_id, log=lambda name, line: None, env=env) as g, \
            Node("burst_pub", domain_id=domain_id, install_signal_handlers=False) as node:
        sub = g.start_command([sys.executable, "-c", SUB], "burst_sub")
        profile = qos.DEFAULT.replace(history=qos.KEEP_ALL)
        pub = node.create_publisher(WRENCH, TOPIC, profile)
        g.wait(lambda: pub.matched_count > 0, 30, "the burst subscriber")
        msg = pub.msg_type()
        for k in range(N):
            msg.wrench.force.x = float(k)
            for _attempt in range(600):  # KEEP_ALL back-pressure: a write blocked > max_blocking_time
                try:                     # (100 ms) returns TIMEOUT unsent; send it again
                    pub.publish(msg)
                    break
                except RuntimeError as exc:
                    assert "(-10)" in str(exc)
            else:
                pytest.fail(f"sample {k} not accepted by the writer for 60 s")
        pub.wait_for_acks(30)
        g.wait(lambda: any(line.startswith("{") for line in sub.lines), 60, "the burst to arrive")
        g.check_alive()
        sub.signal(signal.SIGINT)  # idle in spin: SIGINT ends it cleanly
        assert g.wait_for_exit(sub, 20) == 0
        result = json.loads(next(line for line in sub.lines if line.startswith("{")))
    assert result == {"n": N, "in_order": True, "executor": executor or "listener", "main_thread_only": True}
