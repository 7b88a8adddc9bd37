"""Analysis: linear analyses of the model and metrics of results.

===========  ==============================================================
module       holds
===========  ==============================================================
modal        natural frequencies, buckling load, static states, summary
campbell     Campbell diagram, whirl branches, critical speeds
floquet      Floquet multipliers, parametric instability intervals
torsion      torsional (stick-slip) linear stability
metrics      response metrics of a run (impacts, whirl, stick-slip)
diagnostics  spectra, Poincare sections, bifurcation, Lyapunov exponents
===========  ==============================================================
"""
