"""Sweeps: many cases of one configuration, resumable, on local processes or Dask.

==========  ===============================================================
module      holds
==========  ===============================================================
core        axes and grids, storage, executors, summary
==========  ===============================================================
"""
