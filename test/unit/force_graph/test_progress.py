"""force_graph.progress: plain-line throttling off a terminal, FG_PROGRESS=0, done(), TTY mode via tqdm."""
from __future__ import annotations

import io
from pathlib import Path

import pytest

from force_graph import progress


class FakeClock:
    """Monotonic clock the test advances by hand [s]; counts its reads."""

    def __init__(self) -> None:
        self.t = 100.0
        self.reads = 0

    def __call__(self) -> float:
        self.reads += 1
        return self.t


@pytest.fixture(autouse=True)
def _progress_on(monkeypatch):
    monkeypatch.delenv(progress.ENV, raising=False)


def lines(buf: io.StringIO) -> list[str]:
    return buf.getvalue().splitlines()


def test_plain_bar_prints_at_most_one_line_per_interval():
    buf, clock = io.StringIO(), FakeClock()
    bar = progress.Bar(10.0, "fig9", "s", precision=1, stream=buf, clock=clock, interval_s=5.0)
    assert not bar.tty  # a StringIO is no terminal
    for k in range(1, 641):  # 640 updates over 20 s of clock: 4 lines due (at 5, 10, 15, 20 s)
        clock.t += 1 / 32  # binary fractions: the sums are exact
        bar.set(k / 64)
    assert len(lines(buf)) == 4
    bar.close()
    out = lines(buf)
    assert len(out) == 5 and bar.lines == 5
    assert "\r" not in buf.getvalue()  # plain lines, no carriage-return redraws
    assert out[-1].startswith("fig9: 100% 10.0/10.0 s")
    assert out[0].startswith("fig9:  25% 2.5/10.0 s")


def test_plain_bar_short_run_prints_only_the_final_line():
    buf, clock = io.StringIO(), FakeClock()
    with progress.Bar(200, "play", "msg", stream=buf, clock=clock) as bar:
        for _ in range(200):
            clock.t += 0.001
            bar.update()
    assert lines(buf) == ["play: 100% 200/200 msg (0 s)"]


def test_every_reads_the_clock_only_every_n_updates():
    buf, clock = io.StringIO(), FakeClock()
    bar = progress.Bar(1e4, "loop", stream=buf, clock=clock, every=100)
    reads0 = clock.reads
    for _ in range(10_000):
        bar.update()
    assert clock.reads - reads0 == 100
    assert buf.getvalue() == ""  # the clock did not move: no line before close


def test_fg_progress_0_silences_bars_and_status(monkeypatch):
    monkeypatch.setenv(progress.ENV, "0")
    buf, clock = io.StringIO(), FakeClock()
    with progress.Bar(5.0, "x", "s", stream=buf, clock=clock, interval_s=0.0) as bar:
        for k in range(50):
            clock.t += 1.0
            bar.set(k * 0.1)
    with progress.Status("rec", stream=buf, clock=clock, interval_s=0.0) as st:
        st.update("1 msg")
    assert list(progress.track(range(3), "t", stream=buf)) == [0, 1, 2]
    assert buf.getvalue() == ""
    assert clock.reads == 0


@pytest.mark.parametrize("word", ["false", "OFF", "no"])
def test_fg_progress_false_words(monkeypatch, word):
    monkeypatch.setenv(progress.ENV, word)
    assert not progress.enabled()
    monkeypatch.setenv(progress.ENV, "1")
    assert progress.enabled()


def test_status_builds_its_text_only_when_a_line_is_due():
    buf, clock = io.StringIO(), FakeClock()
    built = []

    def text():
        built.append(clock.t)
        return f"{len(built)} lines"

    st = progress.Status("recording", stream=buf, clock=clock, interval_s=5.0)
    for _ in range(80):  # 80 updates over 10 s: 2 lines due
        clock.t += 0.125
        st.update(text)
    st.close()
    assert lines(buf) == ["recording: 1 lines", "recording: 2 lines", "recording: 3 lines"]
    assert len(built) == 3


def test_track_counts_items_and_closes():
    buf, clock = io.StringIO(), FakeClock()
    assert [x * 2 for x in progress.track([1, 2, 3], "cases", "case", stream=buf, clock=clock)] == [2, 4, 6]
    assert lines(buf) == ["cases: 100% 3/3 case (0 s)"]


def test_tty_mode_redraws_in_place_with_tqdm():
    buf, clock = io.StringIO(), FakeClock()
    bar = progress.Bar(4.0, "sim", "s", precision=1, stream=buf, clock=clock, tty=True)
    for k in range(1, 5):
        clock.t += 1.0
        bar.set(float(k))
    bar.close()
    text = buf.getvalue()
    assert "\r" in text and "sim: 100%" in text and "4.0/4.0 s" in text
    assert bar.lines == 0


def test_bad_arguments_are_refused():
    with pytest.raises(ValueError, match="total"):
        progress.Bar(float("nan"), "x")
    with pytest.raises(ValueError, match="every"):
        progress.Bar(1, "x", every=0)


def test_done_prints_the_paths(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "out").mkdir()
    (tmp_path / "out" / "fig.png").write_bytes(b"")
    buf = io.StringIO()
    line = progress.done([tmp_path / "out", Path("out/fig.png"), "/elsewhere/x.json"], file=buf)
    assert line == "outputs in: out/, out/fig.png, /elsewhere/x.json"
    assert buf.getvalue() == line + "\n"


def test_done_prints_even_with_progress_off(monkeypatch, capsys):
    monkeypatch.setenv(progress.ENV, "0")
    progress.done(None)
    assert capsys.readouterr().out == "outputs in: (no files: the results are printed above)\n"


def test_bar_note_is_built_only_when_a_line_is_drawn():
    buf, clock = io.StringIO(), FakeClock()
    calls = []

    def note():
        calls.append(1)
        return "phase 3, F_z -10.0 N"

    bar = progress.Bar(2.0, "demo", "s", precision=1, stream=buf, clock=clock, interval_s=5.0)
    for k in range(1, 11):
        clock.t += 1.0
        bar.set(k * 0.2, note=note)
    bar.close()
    assert len(calls) == 3  # lines at 5 s and 10 s of clock, and the final one
    assert lines(buf)[-1] == "demo: 100% 2.0/2.0 s (10 s, phase 3, F_z -10.0 N)"
