"""The layers import downwards only (read from the source with ast, function-level imports included).

runtime (force_graph) < robot data (robot_models) < node packages < bring-up < experiments; a
controller never imports the simulator. A string naming a module above (``"pkg.mod:func"``) counts
as an import: the runtime finds such things through entry points (force_graph/plugins.py).
"""
import ast
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[3]
NODE_PACKAGES = ("sim_plant", "force_sensor_driver", "torque_servo", "opspace_controller", "robot_description",
                 "impedance_limits")
ABOVE_NODES = ("force_graph_bringup", "experiments")
FORBIDDEN = {
    "force_graph": ("robot_models",) + NODE_PACKAGES + ABOVE_NODES,
    "robot_models": ("force_graph",) + NODE_PACKAGES + ABOVE_NODES,
    **{pkg: ABOVE_NODES for pkg in NODE_PACKAGES},
    "force_graph_bringup": ("experiments",),
}
CONTROLLERS = ("force_sensor_driver", "torque_servo", "opspace_controller")
MODULE_STRING = re.compile(r"^([a-z_][a-z0-9_]*)(\.[a-z_][a-z0-9_]*)*(:[A-Za-z_]\w*)?$")


def imported_tops(source: str) -> list[tuple[int, str]]:
    """(line, top-level package) of every import in ``source``, and of every string naming a module."""
    found = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            found += [(node.lineno, a.name.split(".")[0]) for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            found.append((node.lineno, node.module.split(".")[0]))
        elif isinstance(node, ast.Constant) and isinstance(node.value, str) and MODULE_STRING.match(node.value) \
                and ("." in node.value or ":" in node.value):
            found.append((node.lineno, node.value.split(".")[0].split(":")[0]))
    return found


def violations(package: str, forbidden: tuple[str, ...]) -> list[str]:
    out = []
    for path in sorted((ROOT / package).rglob("*.py")):
        for line, top in imported_tops(path.read_text()):
            if top in forbidden:
                out.append(f"{path.relative_to(ROOT)}:{line} imports {top}")
    return out


@pytest.mark.parametrize("package", sorted(FORBIDDEN))
def test_a_layer_imports_nothing_above_it(package):
    assert violations(package, FORBIDDEN[package]) == []


@pytest.mark.parametrize("package", CONTROLLERS)
def test_a_controller_never_imports_the_simulator(package):
    assert violations(package, ("sim_plant",)) == []


def test_the_reader_sees_function_level_imports_and_module_strings():
    src = ("def f():\n    from experiments.x import y\n    import sim_plant.node\n"
           "TARGET = 'force_graph_bringup.up:main'\nTEXT = 'not a module name: see experiments'\n")
    assert sorted(imported_tops(src)) == [(2, "experiments"), (3, "sim_plant"), (4, "force_graph_bringup")]
