"""granair's DEM node in Python (docs/python-node.md)."""
