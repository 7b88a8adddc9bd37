"""The one look of every drillvib figure: matplotlib rc settings and the colours.

Use as ``with plt.rc_context(STYLE): ...``; nothing here changes matplotlib's
global state or its backend.
"""

from __future__ import annotations

#: matplotlib rc settings of every figure (applied with ``plt.rc_context``).
STYLE = {
    "figure.dpi": 110,
    "axes.grid": True,
    "grid.alpha": 0.3,
    "axes.spines.top": False,
    "axes.spines.right": False,
    "font.size": 9,
    "axes.titlesize": 10,
    "axes.titleweight": "bold",
    "legend.fontsize": 8,
}
C_WALL = "#c0392b"  #: borehole wall, contact, clearance, backward whirl
C_MAIN = "#1f4e79"  #: the main series
C_ALT = "#e67e22"  #: a second series (bit speed, last revolutions)
C_GREY = "#7f8c8d"  #: marks and notes

__all__ = ["STYLE", "C_WALL", "C_MAIN", "C_ALT", "C_GREY"]
