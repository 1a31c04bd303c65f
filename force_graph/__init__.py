"""force_graph: a ROS 2 Jazzy-compatible node graph for distributed robot force control.

The runtime speaks ROS 2's DDS wire conventions over Eclipse Cyclone DDS; see
``force_graph.node`` for the node API and ``docs/architecture.md`` for the design.
"""

__version__ = "0.1.0"
