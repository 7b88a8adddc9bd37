"""The reproduction of the seed paper, a client of the library.

Ahmadian, H., Nazari, S. & Jalali, H., "Drill string vibration modeling
including coupling effects".  ``drillvib reproduce`` (docs/reproduction.md).

=========== ===============================================================
module      holds
=========== ===============================================================
cases       the paper's numbers, the three readings (preset, contact
            variant, literal), the sensitivity study, speed grids (data)
measures    what is measured per run beyond the metric set; contact window
findings    the findings as records: statement, paper, how ours is
            measured, agreement rule and why; :func:`evaluate`
diagnostics the mechanism beside every verdict (overspeed, stick, whirl,
            rolling, forcing at the resonances) and its text
running     the cases as sweeps of :mod:`drillvib.sweep` (resume, Dask)
figures     one PNG per figure pair of the paper, the contact window
report      ``comparison.md``, strict JSON, the generated docs section
reproduce   :func:`reproduce`: the whole reproduction
attractors  :func:`attractor_study`: which states coexist at a speed and
            their basins (``drillvib attractors``)
=========== ===============================================================
"""

from drillvib.facade import lazy

#: the names this facade gives the layers above without importing their modules until used (PEP 562)
_LAZY = {
    "CONFIGS": "drillvib.paper.cases",
    "attractor_study": "drillvib.paper.attractors",
    "format_study": "drillvib.paper.attractors",
    "readings_of": "drillvib.paper.report",
    "verdict_table": "drillvib.paper.report",
}

__getattr__ = lazy(__name__, _LAZY)


#: the public surface of this subpackage: what the layers above may import
__all__ = [
    "CONFIGS",
    "attractor_study",
    "format_study",
    "readings_of",
    "reproduce",
    "verdict_table",
]
