"""What the reproduction measures on a run: selections of the library's metric set.

Every number is defined once, in :mod:`drillvib.analysis.metrics`
(docs/metrics.md); the reproduction only selects and renames:

* :func:`run_metrics` -- :func:`~drillvib.analysis.metrics.reproduction_metrics`
  (``impacts`` = ``impact_count``, ``peak_force_n`` = ``impact_peak_force_max_n``,
  ``tail_max_radial_deflection_m`` over the last ``TAIL_FRACTION`` of the run,
  ``counts`` and ``status``);
* :func:`impact_counts` -- the impact counts a reader of the paper might have
  meant (located entries, sampled counts; solver steps in contact are NaN);
* :func:`contact_window` -- the speeds with contact of a sweep line
  (:func:`drillvib.analysis.windows.contact_window`, the one definition).

No definition is tuned to hit a printed number.
"""

from __future__ import annotations

from drillvib.analysis.metrics import TAIL_FRACTION, impact_counts
from drillvib.analysis.metrics import reproduction_metrics as run_metrics
from drillvib.analysis.windows import contact_window

__all__ = ["impact_counts", "run_metrics", "contact_window", "TAIL_FRACTION"]
