"""The analysis stage: what a run's log says.

- :mod:`.metrics`: per-segment metrics computed as the log streams, the summary table;
- :mod:`.stops`: stop figures and window maxima; :mod:`.switches`: the segments that happened;
- :mod:`.units`: the units of the metrics and their rounding;
- :mod:`.gains`: the gain theory of eqs. (16)–(32).
"""
