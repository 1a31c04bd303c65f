"""Generated documents agree with the code they are generated from."""

import contextlib
import io
from pathlib import Path

from force_graph import plugins
from force_graph.tools import param_docs

ROOT = Path(__file__).resolve().parents[3]


def test_parameters_doc_is_current(domain_id):
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        param_docs.main()
    assert (ROOT / "docs" / "parameters.md").read_text() == out.getvalue(), \
        "docs/parameters.md is stale: run `make docs`"


def test_topics_doc_names_every_node_and_project_message():
    text = (ROOT / "docs" / "topics.md").read_text()
    from force_graph import msgs
    for name in msgs.project_types():
        assert name in text, f"{name} missing from docs/topics.md"
    for node in plugins.nodes():
        if node.startswith("wrench_"):
            continue  # examples, not part of the control graph
        assert node in text, f"node {node} missing from docs/topics.md"
