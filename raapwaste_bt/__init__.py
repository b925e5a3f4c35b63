"""The behavior-tree sorting controller (py_trees).

Pure core (no rclpy): ``ports`` (the plain-Python interfaces the tree talks to), ``tree``
(``create_root(ports, config)``, ``snapshot``), ``behaviours``, ``timing`` (sim-clock SimTimer
and SimTimeout), ``home`` (the Ruckig way home), ``config``. ROS adapter: ``conversions``,
``node`` (``raapwaste-sorting-controller``).
"""
