"""Bringing up a RaapWaste node graph from a YAML launch description, one process a node."""
