"""Command-line interface: parse, call one library function, write.

==========  ===============================================================
module      holds
==========  ===============================================================
main        the ``drillvib`` group, ``run``, ``modes``, ``config``, ``main``
post        ``metrics`` and ``plot`` of a result file
stability   ``stability``
sweep       ``sweep``
reproduce   ``reproduce``
==========  ===============================================================
"""

from drillvib.cli.main import main as main

__all__ = ["main"]
