"""robot_state_publisher's parameters.yaml: the tool defaults stay robot_models.ToolParams'."""
from robot_description.node import SCHEMA
from robot_models import ToolParams


def test_tool_defaults_are_tool_params_defaults():
    defaults = {d.name: d.default for d in SCHEMA.decls}
    assert (defaults["tool.mass"], defaults["tool.com_offset"], defaults["tool.tip_offset"]) == \
        (ToolParams.mass, ToolParams.com_offset, ToolParams.tip_offset)
