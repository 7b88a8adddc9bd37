"""SymPy, the optional extra ``verify``, imported in one place with a one-line ImportError if missing.

Every module of :mod:`drillvib.verification` takes ``sp`` from here, so the
message that names the extra is written once.
"""

try:
    import sympy as sp
except ImportError as exc:  # an optional extra: say which, in one line
    raise ImportError("drillvib.verification needs SymPy: pip install drillvib[verify]") from exc

__all__ = ["sp"]
