"""What the reproduction measures on a run: selections of the library's metric set.

Every number is defined once, in :mod:`drillvib.analysis.metrics`
(docs/metrics.md); the reproduction only selects and renames:

* :func:`run_metrics` -- :func:`~drillvib.analysis.metrics.reproduction_metrics`
  (``impacts`` = ``impact_count``, ``peak_force_n`` = ``impact_peak_force_max_n``,
  ``tail_max_radial_deflection_m`` over the last ``TAIL_FRACTION`` of the run,
  ``counts`` and ``status``);
* :func:`run_metrics_of` -- the same selection from a run's recorded metric set
  (a sweep's index or summary: :func:`drillvib.analysis.metrics.case_metrics`
  over the whole run), for the cases that keep no time series;
* :func:`impact_counts` -- the impact counts a reader of the paper might have
  meant (located entries, sampled counts; solver steps in contact are NaN);
* :func:`contact_window` -- the speeds with contact of a sweep line
  (:func:`drillvib.analysis.windows.contact_window`, the one definition).

No definition is tuned to hit a printed number.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

from drillvib.analysis.metrics import IMPACT_COUNTS, REPRODUCTION, TAIL_FRACTION, impact_counts, select
from drillvib.analysis.metrics import reproduction_metrics as run_metrics
from drillvib.analysis.windows import contact_window

__all__ = ["impact_counts", "run_metrics", "run_metrics_of", "contact_window", "TAIL_FRACTION"]


def run_metrics_of(values: Mapping[str, float]) -> dict:
    """:func:`run_metrics` of a run from its metric set (the keys of
    :func:`~drillvib.analysis.metrics.case_metrics`, ``status`` included), as a sweep records it.

    The same selections (:data:`~drillvib.analysis.metrics.REPRODUCTION`,
    :data:`~drillvib.analysis.metrics.IMPACT_COUNTS`) of the same numbers: equal
    to ``run_metrics(ds)`` of the run's Dataset (the sweep stores the floats
    exactly; JSON keeps every bit of a float).
    """
    out = select(values, REPRODUCTION)
    out["counts"] = {**select(values, IMPACT_COUNTS), "solver_steps_in_contact": math.nan}
    out["status"] = int(values["status"])
    return out
