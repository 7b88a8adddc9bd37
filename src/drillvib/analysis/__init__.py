"""Analysis: linear analyses of the model, and metrics and diagnostics of results.

Modules, in data-flow order (linear analyses of a :class:`~drillvib.model.assembly.Model`
first, then measures of a result Dataset):

===============  ==============================================================
module           holds
===============  ==============================================================
modal            natural frequencies (lateral, axial, torsional), buckling
                 load, the exact parametric speeds, :func:`modes_summary`
whirl            the one solver of the gyroscopic whirl eigenproblem; exact
                 synchronous (critical) and parametric speeds
campbell         Campbell diagram with MAC tracking, whirl mode shapes, the
                 critical-speed table
floquet          Floquet multipliers, parametric instability intervals, the
                 stability chart
torsion          linear stability of steady rotation of the torsional chain
stability        the stability summary of a configuration (``drillvib stability``)
series           measures of sampled series: time fractions, interval unions,
                 whirl direction and its runs
events           the located event rows of a run (impacts, stick phases), the
                 analysis window, what a run locates
metrics          the one metric set of a run (:func:`response_metrics`) and its
                 selections (:func:`summary`, :func:`case_metrics`...)
windows          contact windows of a speed sweep (one definition)
spectra          Welch spectra and spectrograms
poincare         stroboscopic Poincare sections
lyapunov         the largest Lyapunov exponent
bha_modes        the BHA's FE modes: lateral modes under the axial load, whirl
                 speeds (Campbell), buckling factor, axial and torsional modes
bha_statics      the BHA's static state in an inclined hole with wall contact
critical_speeds  critical speeds by excitation order and the RPM bands to avoid
bha_summary      what ``drillvib modes`` and ``drillvib statics`` print
tool_logs        MWD-style window statistics: RMS, peaks, shocks by level,
                 stick-slip indices, whirl shares
convergence      metrics against basis size and tolerance, the verdicts
ensembles        ensembles and batch means: metrics with confidence intervals
mechanisms       what drives a verdict: overspeed, time stuck, whirl shares
                 against pure rolling, forcing at the lateral resonance
attractors       the states a run ends in (no contact, forward whirl, rolling
                 or slipping backward whirl) and families of perturbed starts
===============  ==============================================================

Imports the layers below (config, physics, model, integrate, results, simulate).
"""
