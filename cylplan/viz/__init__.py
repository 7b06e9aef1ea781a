"""Seeing it: meshcat scenes and matplotlib figures. Nothing below cylplan.viz imports it.

Importing it does not import matplotlib (``display``): only a notebook that makes a figure pays for it.
"""

from . import display

display.register_display()
