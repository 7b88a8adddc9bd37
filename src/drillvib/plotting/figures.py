"""The former single plotting module: re-exports only, for ``from drillvib.plotting.figures import ...``.

New code imports from :mod:`drillvib.plotting` (or :mod:`drillvib.plotting.style`
for the colours); this module defines nothing and goes once no caller is left.
"""

from drillvib.plotting.dispatch import KINDS as KINDS
from drillvib.plotting.dispatch import plot as plot
from drillvib.plotting.linear import plot_campbell as plot_campbell
from drillvib.plotting.linear import plot_stability_chart as plot_stability_chart
from drillvib.plotting.run import plot_contact as plot_contact
from drillvib.plotting.run import plot_deflection as plot_deflection
from drillvib.plotting.run import plot_orbit as plot_orbit
from drillvib.plotting.run import plot_run as plot_run
from drillvib.plotting.run import plot_timeseries as plot_timeseries
from drillvib.plotting.run import plot_whirl as plot_whirl
from drillvib.plotting.sections import plot_bifurcation as plot_bifurcation
from drillvib.plotting.sections import plot_poincare as plot_poincare
from drillvib.plotting.spectra import plot_spectrogram as plot_spectrogram
from drillvib.plotting.spectra import plot_spectrum as plot_spectrum
from drillvib.plotting.style import C_ALT as C_ALT
from drillvib.plotting.style import C_GREY as C_GREY
from drillvib.plotting.style import C_MAIN as C_MAIN
from drillvib.plotting.style import C_WALL as C_WALL
from drillvib.plotting.style import STYLE as STYLE
