"""The reproduction of the seed paper, a client of the library.

Ahmadian, H., Nazari, S. & Jalali, H., "Drill string vibration modeling
including coupling effects".

==========  ===============================================================
module      holds
==========  ===============================================================
reproduce   every case of the paper, figures, comparison table
==========  ===============================================================
"""
