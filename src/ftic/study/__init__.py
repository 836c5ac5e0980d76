"""The study stage: many runs, on top of the single-run API.

- :mod:`.comparison`: one scenario under several controllers (Fig. 6);
- :mod:`.sweep_file`: a sweep file and its points; :mod:`.sweep`: the sweep on Dask;
  :mod:`.sweep_plot`: ``sweep.png``.
"""
