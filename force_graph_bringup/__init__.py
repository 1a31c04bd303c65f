"""Bring-up of the whole force-control graph, above the runtime and the node packages.

- ``up``: ``fgraph up`` (presets, modes, start posture, arming, the live status line);
- ``presets/*.yaml``: the paper's and a modern graph, in the ROS 2 params-file layout;
- ``commanders``: the square-wave torque commander node (Pfeffer, Khatib & Hake 1989 Fig 9).

Every executable and plug-in (``fgraph up`` among them) is declared in setup.py.
"""
