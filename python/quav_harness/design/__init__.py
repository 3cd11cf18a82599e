"""Gains designed for a vehicle: the scaling law (scaling.py) and ``quav-harness design`` (command.py)."""
