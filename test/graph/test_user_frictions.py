"""Issue 35's walkthrough of a new user: each friction it found, as a test that failed before the fix."""
import subprocess
import sys

import pytest

from force_graph import dds_config
from force_graph.launch import fgraph_argv


def _first_line_then_close(argv, domain_id) -> subprocess.CompletedProcess:
    """``argv | head -1``: read one line, close the pipe, let the command finish."""
    proc = subprocess.Popen(argv, env=dds_config.child_env(domain_id), stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    first = proc.stdout.readline()
    proc.stdout.close()
    err = proc.stderr.read()
    return subprocess.CompletedProcess(argv, proc.wait(60), first, err)


@pytest.mark.parametrize("argv", [
    [sys.executable, "-c", "from opspace_controller.node import main; raise SystemExit(main())", "--help"],
    fgraph_argv("interface", "list"),
], ids=["node --help", "fgraph interface list"])
def test_a_closed_pipe_ends_a_command_quietly(argv, domain_id):
    out = _first_line_then_close(argv, domain_id)
    assert out.stdout and out.returncode == 0 and "Traceback" not in out.stderr, out.stderr[-2000:]
