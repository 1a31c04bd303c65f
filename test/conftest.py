"""Layer marks for test/ (unit, graph, experiments, faults); the fixtures are the installed plugin's."""

import sys
from pathlib import Path

import pytest


# test/fixtures/ holds plain helper modules (``from fixtures.bag_samples import ...``) that
# --import-mode=importlib would not find otherwise
sys.path.insert(0, str(Path(__file__).resolve().parent))

# The fixtures (domain_id, module_domain_id, graph, probe) and the loopback DDS configuration come
# from force_graph's pytest plugin (force_graph/testing.py, entry point pytest11), as for any user.


_LAYERS = ("unit", "graph", "experiments", "faults")


def pytest_collection_modifyitems(config, items):
    """Mark each test with its layer (test/unit, test/graph, test/experiments, test/faults): ``-m unit`` etc."""
    for item in items:
        parts = item.path.relative_to(config.rootpath).parts
        layer = parts[1] if len(parts) > 2 and parts[0] == "test" else None
        if layer in _LAYERS:
            item.add_marker(getattr(pytest.mark, layer))
