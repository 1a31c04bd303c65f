"""``fgraph bag play`` / ``fgraph bag record`` as processes: a progress line on stderr, ``outputs in:`` last on stdout.

stderr is a pipe here (no terminal), so the progress module prints plain lines: at most one every
few seconds and always a final one on close; these tests assert on the final ones only.
"""

from __future__ import annotations

import os
import re
import signal
import subprocess
import warnings
from pathlib import Path

from fixtures.bag_samples import JOINT_STATE, joint_state
from force_graph import dds_config, msgs, progress, qos
from force_graph.bag import BagWriter, load_metadata, read_raw
from force_graph.launch import fgraph_argv, run_fgraph

N = 200  # JointState messages at 100 Hz in the source bag (reliable QoS: none may be lost)


def make_bag(folder: Path) -> None:
    ts = msgs.typestore()
    t0 = 1_700_000_000_000_000_000
    with BagWriter(folder, [("/joint_states", JOINT_STATE, qos.DEFAULT)], typestore=ts) as bag:
        for i in range(N):
            t = t0 + i * 10_000_000
            bag.write("/joint_states", ts.serialize_cdr(joint_state(ts, i, t), JOINT_STATE), t)


def on_disk(folder: Path) -> int:
    """Messages already in the last file of a bag still being recorded (0 while a chunk is open)."""
    files = sorted(folder.glob("*.mcap"))
    if not files:
        return 0
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            return sum(1 for _ in read_raw(files[-1]))
        except Exception:  # a chunk being written right now
            return 0


def test_bag_play_and_record_show_progress_and_end_with_their_outputs(graph, domain_id, tmp_path, monkeypatch):
    monkeypatch.delenv(progress.ENV, raising=False)
    source, copy = tmp_path / "source", tmp_path / "copy"
    make_bag(source)
    rec = subprocess.Popen(fgraph_argv("bag", "record", "-o", str(copy), "/joint_states"),
                           env=dds_config.child_env(domain_id), stdin=subprocess.DEVNULL,
                           stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True)
    try:
        play = run_fgraph(["bag", "play", str(source), "-r", "4", "--wait-for-subscribers", "20"], domain_id)
        assert play.returncode == 0, play.stdout + play.stderr
        # the bar's final line (plain, since stderr is a pipe): the whole bag time played
        assert re.search(r"^playing: 100% 2\.0/2\.0 s bag time \(\d+ s\)$", play.stderr, re.M), play.stderr
        assert "\r" not in play.stderr
        assert play.stdout.splitlines()[-1] == (
            f"outputs in: {N} messages published on DDS domain {domain_id}, no files written")

        graph.wait(lambda: on_disk(copy) >= N, 20, f"recorder to store {N} messages")
        rec.send_signal(signal.SIGINT)
        out, err = rec.communicate(timeout=30)
    finally:
        if rec.poll() is None:
            rec.kill()
            rec.communicate()
    assert rec.returncode == 0, out + err
    status = [line for line in err.splitlines() if line.startswith("recording: ")]
    assert status, err
    assert re.fullmatch(rf"recording: {N} messages on 1 topics, \d+\.\d MB, \d+ msg/s, lost 0", status[-1]), status
    lines = out.splitlines()
    assert lines[-1] == f"outputs in: {copy}/"
    assert load_metadata(copy).message_count == N  # the outputs line names the finished bag


def test_fg_progress_0_keeps_only_the_outputs_line(domain_id, tmp_path):
    source = tmp_path / "source"
    make_bag(source)
    play = run_fgraph(["bag", "play", str(source), "--fast"], domain_id, input_env={**os.environ, progress.ENV: "0"})
    assert play.returncode == 0, play.stdout + play.stderr
    assert "playing:" not in play.stderr
    assert play.stdout.splitlines()[-1].startswith(f"outputs in: {N} messages published")
