"""Figures' pictures in IPython, registered without importing matplotlib (``register_display``).

A pyplot-free ``matplotlib.figure.Figure`` (what ``figures`` makes) has no
picture of its own in a notebook unless the inline backend happens to be
active. ``register_display``, run when ``cylplan.viz`` is imported inside
IPython, gives figures and their axes a PNG and an HTML image with their text
alternative (``figures.png_of``, ``figures.html_of``). It names the classes
instead of importing them, so matplotlib is imported when a notebook makes its
first figure, not by every explorer: half a second less to start a notebook
that draws none.

PNG is what every front end shows and nbconvert's HTML embeds; SVG is not
registered (JupyterLab would prefer it, and an SVG of Fig. 2's 20 000-point
scatter is megabytes): ``figures.save`` writes SVG for handouts.
"""

from __future__ import annotations

#: The classes pictured, by module and name: IPython matches them along an object's MRO once matplotlib is in use.
FIGURE = ("matplotlib.figure", "Figure")
AXES = ("matplotlib.axes._axes", "Axes")


def _png(fig):
    from .figures import png_of

    return png_of(fig)


def _html(fig):
    from .figures import html_of

    return html_of(fig)


def register_display(shell=None) -> bool:
    """Give pyplot-free figures (and their axes) their pictures in ``shell`` (IPython's, by default); True if so."""
    if shell is None:
        try:
            from IPython import get_ipython
        except ImportError:
            return False
        shell = get_ipython()
    if shell is None or not hasattr(shell, "display_formatter"):
        return False
    formatters = shell.display_formatter.formatters
    for kind, picture in (("image/png", _png), ("text/html", _html)):
        formatters[kind].for_type_by_name(*FIGURE, picture)
        formatters[kind].for_type_by_name(*AXES, lambda ax, picture=picture: picture(ax.figure))
    return True
