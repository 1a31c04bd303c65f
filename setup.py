"""force_graph: ament_python package (colcon build) and plain pip package (pip install -e .)."""

from glob import glob

from setuptools import find_packages, setup

PACKAGE = "force_graph"

# Every executable and plug-in the package installs. The runtime (force_graph) never imports what stands
# above it; it finds these by entry-point group (force_graph/plugins.py):
# - NODES: node executables "module:function(argv)": console scripts (lib/force_graph, for
#   `ros2 run force_graph NAME`) and group force_graph.nodes (`fgraph run NAME`, force_graph.launch);
# - VERBS: `fgraph` verbs of the packages above the runtime (group force_graph.verbs);
# - BRINGUP: the whole-graph bring-up behind the test plugin's graph.up() (group force_graph.bringup).
NODES = {
    "sim_plant": "sim_plant.node:main",
    "force_sensor_driver": "force_sensor_driver.node:main",
    "torque_servo": "torque_servo.node:main",
    "dynamics_coefficients": "opspace_controller.dynamics_node:main",
    "opspace_controller": "opspace_controller.node:main",
    "wrench_talker": "force_graph.examples.wrench_talker:main",
    "wrench_listener": "force_graph.examples.wrench_listener:main",
    "square_wave_commander": "force_graph_bringup.commanders:commander_main",
    "robot_state_publisher": "robot_description.node:main",
}

TOOLS = {
    "fgraph": "force_graph.cli:main",
}

VERBS = {
    "up": "force_graph_bringup.up:main",
    "impedance-limits": "impedance_limits.cli:main",
}

BRINGUP = {
    "graph": "force_graph_bringup.up",
}
EXECUTABLES = {**TOOLS, **NODES}


def _group(entries: dict) -> list[str]:
    return [f"{name} = {target}" for name, target in entries.items()]


setup(
    name=PACKAGE,
    version="0.1.0",
    python_requires=">=3.10",
    packages=find_packages(include=[
        "force_graph", "force_graph.*", "force_graph_bringup", "force_graph_bringup.*", "msg_defs",
        "robot_models", "robot_models.*",
        "impedance_limits", "impedance_limits.*", "robot_description", "robot_description.*",
        "experiments", "experiments.*",
        "sim_plant", "sim_plant.*", "torque_servo", "torque_servo.*",
        "force_sensor_driver", "force_sensor_driver.*", "opspace_controller", "opspace_controller.*",
    ]),
    package_data={"force_graph": ["cyclonedds.xml"], "force_graph_bringup": ["presets/*.yaml"],
                  "msg_defs": ["msg/*.msg", "srv/*.srv", "srv/*/*.srv", "package.xml", "CMakeLists.txt"],
                  "torque_servo": ["parameters.yaml"], "sim_plant": ["parameters.yaml"],
                  "force_sensor_driver": ["parameters.yaml"], "robot_description": ["parameters.yaml"],
                  # parameters.yaml (opspace_controller), dynamics_parameters.yaml (dynamics_coefficients)
                  "opspace_controller": ["*.yaml"]},
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + PACKAGE]),
        ("share/" + PACKAGE, ["package.xml"]),
        ("share/" + PACKAGE + "/msg", glob("msg_defs/msg/*.msg")),
        ("share/" + PACKAGE + "/srv", glob("msg_defs/srv/*.srv")),
    ],
    install_requires=["setuptools"],
    zip_safe=False,
    maintainer="force_graph maintainers",
    maintainer_email="force-graph@example.com",
    description="ROS 2 node graph for distributed robot force control on Cyclone DDS",
    license="Apache-2.0",
    entry_points={"console_scripts": _group(EXECUTABLES),
                  "force_graph.nodes": _group(NODES),
                  "force_graph.verbs": _group(VERBS),
                  "force_graph.bringup": _group(BRINGUP),
                  # the pytest plugin (fixtures domain_id, graph, probe): installing the package is enough
                  "pytest11": ["force_graph.testing = force_graph.testing"]},
)
