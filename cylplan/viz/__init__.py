"""Seeing it: matplotlib figures (and, later, meshcat scenes). Nothing below cylplan.viz imports it."""
