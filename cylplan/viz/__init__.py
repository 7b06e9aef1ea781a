"""Seeing it: meshcat scenes and matplotlib figures. Nothing below cylplan.viz imports it."""

from . import figures

figures.register_display()
