"""Where the project's files are: the one place that works out the checkout's root.

The packages are installed editable from the checkout (``tools/bootstrap.py``), so the
configuration, URDFs and data they read sit beside them.
"""

from __future__ import annotations

from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
"""The checkout's root."""
CONFIG_DIR = REPO / 'config'
"""ROS parameter files, robot and gripper YAMLs, launch descriptions, the DDS profile."""
