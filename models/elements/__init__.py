"""Structural elements (wire, and later spring and rod) that devices are built from."""
