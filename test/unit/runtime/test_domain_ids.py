"""The test plugin's domain ids: each pytest-xdist worker draws from its own share of 1..200."""
from force_graph import testing


def _draw(monkeypatch, worker: str | None, count: str | None, n: int) -> list[int]:
    for key, value in (("PYTEST_XDIST_WORKER", worker), ("PYTEST_XDIST_WORKER_COUNT", count)):
        if value is None:
            monkeypatch.delenv(key, raising=False)
        else:
            monkeypatch.setenv(key, value)
    monkeypatch.setattr(testing, "_ids", None)
    return [testing.next_domain_id() for _ in range(n)]


def test_two_workers_never_share_a_domain(monkeypatch):
    a = _draw(monkeypatch, "gw0", "2", 250)
    b = _draw(monkeypatch, "gw1", "2", 250)
    assert not set(a) & set(b)
    assert all(1 <= d <= testing.DOMAIN_IDS for d in a + b)
    assert len(set(a)) == len(set(b)) == testing.DOMAIN_IDS // 2        # each cycles through its whole share


def test_without_workers_every_id_is_drawn_in_turn(monkeypatch):
    ids = _draw(monkeypatch, None, None, testing.DOMAIN_IDS)
    assert sorted(ids) == list(range(1, testing.DOMAIN_IDS + 1))
