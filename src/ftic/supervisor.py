"""Mode selection (Remark 4, Fig. 1): the timeline, overridden by a latched safety stop.

The timeline says which segment (mode, reference) is active at time ``t``. Whatever it says,
the safety stop is forced as soon as the human force reaches the threshold, ``‖f_h‖ ≥ R``, and
stays on (latched) until :meth:`Supervisor.reset`. Human motion intention (AIM vs PIM chosen
from measurements) is left to the timeline for now.
"""

from __future__ import annotations

import bisect
from collections.abc import Sequence

from .signals import TIME_TOLERANCE


class Supervisor:
    """Chooses the active law index at each tick.

    Args:
        starts: start times [s] of the timeline's segments, increasing; law ``i`` is active on
            ``[starts[i], starts[i+1])``.
        R: force threshold [N] of the safety stop (``‖f_h‖ ≥ R``), ``inf`` to disable.
        stop: index of the law used for a force-triggered stop.
        is_stop: for each segment, whether it is itself a stop (SSM) segment; a force that
            triggers during one latches onto that segment's law rather than ``stop``.
        tolerance: times within this of a start [s] count as past it (floating-point ticks).

    Attributes:
        latched_at: time [s] the force triggered the stop, or ``None``.
    """

    def __init__(
        self,
        starts: Sequence[float],
        R: float,
        stop: int,
        is_stop: Sequence[bool] | None = None,
        tolerance: float = TIME_TOLERANCE,
    ) -> None:
        self.starts = [float(s) - tolerance for s in starts]
        self.R = float(R)
        self.stop = int(stop)
        self.is_stop = list(is_stop) if is_stop is not None else [False] * len(self.starts)
        self.latched_at: float | None = None
        self._latched = self.stop

    def reset(self) -> None:
        self.latched_at = None

    def select(self, t: float, force_norm: float | None = None) -> int:
        """Index of the law to apply at ``t``, given the measured ``‖f_h‖`` [N].

        ``force_norm=None`` means no force measurement this tick: only the timeline (and an
        earlier latch) decide.
        """
        if self.latched_at is not None:
            return self._latched
        i = max(bisect.bisect_right(self.starts, t) - 1, 0)
        if force_norm is not None and force_norm >= self.R:
            self.latched_at = t
            self._latched = i if self.is_stop[i] else self.stop
            return self._latched
        return i
