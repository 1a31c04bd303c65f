"""Shared fixtures: a test-unique DDS domain id, the project's loopback DDS configuration."""

import itertools
import os
import sys
from pathlib import Path

import pytest

from force_graph import dds_config

# test/fixtures/ holds plain helper modules (``from fixtures.bag_samples import ...``) that
# --import-mode=importlib would not find otherwise
sys.path.insert(0, str(Path(__file__).resolve().parent))

dds_config.ensure_config()  # every test and child process uses the loopback-only configuration

# Domain ids 1..200, starting at a pid-dependent offset so two concurrent runs rarely collide.
_ids = itertools.count((os.getpid() % 97) * 2)


@pytest.fixture
def domain_id(monkeypatch):
    value = 1 + next(_ids) % 200
    monkeypatch.setenv(dds_config.ENV_DOMAIN, str(value))
    return value


@pytest.fixture(scope="module")
def module_domain_id():
    """A test-unique domain id for a module's shared graph runs (passed explicitly, no env change)."""
    return 1 + next(_ids) % 200


@pytest.fixture
def graph(domain_id):
    from force_graph.launch import Graph
    lines = []
    g = Graph(domain_id, log=lambda name, line: lines.append(f"[{name}] {line}"))
    g.lines = lines
    try:
        yield g
    finally:
        g.stop_all()


_LAYERS = {"unit": "unit", "graph": "graph", "experiments": "experiments"}


def pytest_collection_modifyitems(config, items):
    """Mark each test with its layer (test/unit, test/graph, test/experiments): ``-m unit`` etc."""
    for item in items:
        parts = item.path.relative_to(config.rootpath).parts
        layer = parts[1] if len(parts) > 2 and parts[0] == "test" else None
        if layer in _LAYERS:
            item.add_marker(getattr(pytest.mark, _LAYERS[layer]))
