"""The behavior-tree sorting controller (py_trees)."""
