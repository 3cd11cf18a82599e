"""Helpers every command shares, one of each: argument types and the one-line parser.

Imports nothing else from ``quav_harness`` (the bottom of the package).
"""
