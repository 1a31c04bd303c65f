"""force_graph: ament_python package (colcon build) and plain pip package (pip install -e .)."""

import runpy
from glob import glob
from pathlib import Path

from setuptools import find_packages, setup

PACKAGE = "force_graph"

# One list of executables, shared with `fgraph run`.
_registry = runpy.run_path(str(Path(__file__).parent / "force_graph" / "registry.py"))
EXECUTABLES = {**_registry["TOOLS"], **_registry["NODES"]}

setup(
    name=PACKAGE,
    version="0.1.0",
    python_requires=">=3.10",
    packages=find_packages(include=[
        "force_graph", "force_graph.*", "msg_defs", "robot_models", "robot_models.*",
        "impedance_limits", "impedance_limits.*", "robot_description", "robot_description.*",
        "experiments", "experiments.*",
        "sim_plant", "sim_plant.*", "torque_servo", "torque_servo.*",
        "force_sensor_driver", "force_sensor_driver.*", "opspace_controller", "opspace_controller.*",
    ]),
    package_data={"force_graph": ["cyclonedds.xml", "presets/*.yaml"],
                  "msg_defs": ["msg/*.msg", "srv/*.srv", "srv/*/*.srv", "package.xml", "CMakeLists.txt"],
                  "torque_servo": ["parameters.yaml"], "sim_plant": ["parameters.yaml"],
                  "force_sensor_driver": ["parameters.yaml"], "opspace_controller": ["*.yaml"]},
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
    entry_points={"console_scripts": [f"{name} = {target}" for name, target in EXECUTABLES.items()],
                  # the pytest plugin (fixtures domain_id, graph, probe): installing the package is enough
                  "pytest11": ["force_graph.testing = force_graph.testing"]},
)
