"""Re-exports of the nonlinear diagnostics, which now live in three modules.

===========  ==============================================================
module       holds
===========  ==============================================================
spectra      Welch power spectra, spectrograms
poincare     stroboscopic Poincare sections
lyapunov     the largest Lyapunov exponent (Benettin), the model's flow map
===========  ==============================================================

Kept only for the callers that still import ``drillvib.analysis.diagnostics``;
import from the modules above.  The bifurcation diagram runs many cases, so it
is built on the sweep: :func:`drillvib.sweep.bifurcation_diagram`.
"""

from drillvib.analysis.lyapunov import LyapunovEstimate as LyapunovEstimate
from drillvib.analysis.lyapunov import batch_means as batch_means
from drillvib.analysis.lyapunov import largest_lyapunov as largest_lyapunov
from drillvib.analysis.lyapunov import model_flow as model_flow
from drillvib.analysis.lyapunov import model_lyapunov as model_lyapunov
from drillvib.analysis.lyapunov import state_scale as state_scale
from drillvib.analysis.poincare import SECTION_VARIABLES as SECTION_VARIABLES
from drillvib.analysis.poincare import forcing_period as forcing_period
from drillvib.analysis.poincare import poincare_section as poincare_section
from drillvib.analysis.poincare import section_spread as section_spread
from drillvib.analysis.poincare import section_times as section_times
from drillvib.analysis.spectra import dominant_frequency as dominant_frequency
from drillvib.analysis.spectra import power_spectrum as power_spectrum
from drillvib.analysis.spectra import spectrogram as spectrogram
