"""The test plugin's domain ids: each pytest-xdist worker draws from its own share of 1..200, and a
domain another test run on this machine holds is never handed out."""
import subprocess
import sys

import pytest

from force_graph import testing


def _draw(monkeypatch, worker: str | None, count: str | None, n: int, release: bool = True) -> list[int]:
    for key, value in (("PYTEST_XDIST_WORKER", worker), ("PYTEST_XDIST_WORKER_COUNT", count)):
        if value is None:
            monkeypatch.delenv(key, raising=False)
        else:
            monkeypatch.setenv(key, value)
    monkeypatch.setattr(testing, "_ids", None)
    out = []
    for _ in range(n):
        out.append(testing.next_domain_id())
        if release:
            testing.release_domain_id(out[-1])
    return out


def test_two_workers_never_share_a_domain(monkeypatch):
    a = _draw(monkeypatch, "gw0", "2", 250)
    b = _draw(monkeypatch, "gw1", "2", 250)
    assert not set(a) & set(b)
    assert all(1 <= d <= testing.DOMAIN_IDS for d in a + b)
    share = testing.DOMAIN_IDS // 2
    assert set(a) <= {1 + 2 * j for j in range(share)} and set(b) <= {2 + 2 * j for j in range(share)}
    # each cycles through its whole share, less the few ids other test processes (the run's other
    # worker, a concurrent run) hold right now
    assert len(set(a)) >= share - 8 and len(set(b)) >= share - 8, (len(set(a)), len(set(b)))


def test_without_workers_every_free_id_is_drawn_in_turn(monkeypatch):
    ids = _draw(monkeypatch, None, None, 40, release=False)              # held: drawn once each
    try:
        assert len(set(ids)) == 40 and all(1 <= d <= testing.DOMAIN_IDS for d in ids)
        steps = {(b - a) % testing.DOMAIN_IDS for a, b in zip(ids, ids[1:])}
        assert steps <= set(range(1, 40)), steps                         # in turn, skipping only held ones
    finally:
        for d in ids:
            testing.release_domain_id(d)


def test_a_domain_another_run_holds_is_skipped(monkeypatch):
    """A second process (another test run) reserves a domain: this run's next draw passes it by, and
    gets it once that process is gone."""
    monkeypatch.delenv("PYTEST_XDIST_WORKER", raising=False)
    monkeypatch.delenv("PYTEST_XDIST_WORKER_COUNT", raising=False)
    monkeypatch.setattr(testing, "_ids", None)
    first = testing.next_domain_id()                                      # where this run's turn is
    testing.release_domain_id(first)
    taken = first % testing.DOMAIN_IDS + 1                               # the id this run draws next
    holder = subprocess.Popen([sys.executable, "-c", "import sys; from force_graph import testing; "
                               f"assert testing._reserve({taken}); print('held', flush=True); sys.stdin.read()"],
                              stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "held"
        got = testing.next_domain_id()
        testing.release_domain_id(got)
        assert got != taken
    finally:
        holder.stdin.close()
        holder.wait(timeout=30)
    monkeypatch.setattr(testing, "_ids", None)
    again = [testing.next_domain_id() for _ in range(5)]      # from the same start: taken is free again
    for d in again:
        testing.release_domain_id(d)
    assert taken in again


def test_every_domain_held_is_a_clear_error(monkeypatch):
    monkeypatch.setenv("PYTEST_XDIST_WORKER_COUNT", "200")               # a share of one id each
    d = None
    for worker in range(200):          # a share whose one id no concurrent test (this run's other worker) holds
        monkeypatch.setenv("PYTEST_XDIST_WORKER", f"gw{worker}")
        monkeypatch.setattr(testing, "_ids", None)
        try:
            d = testing.next_domain_id()
            break
        except RuntimeError:
            continue
    assert d is not None
    try:
        with pytest.raises(RuntimeError, match="no free test domain"):
            testing.next_domain_id()
    finally:
        testing.release_domain_id(d)
