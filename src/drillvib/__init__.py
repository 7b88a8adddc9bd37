"""drillvib: coupled axial-lateral-torsional drill-string vibration (Ahmadian, Nazari & Jalali)."""

__version__ = "0.1.0"
