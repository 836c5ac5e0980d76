"""Mode selection (Remark 4, Fig. 1): a timeline or the human's intention, overridden by a
latched safety stop.

Two supervisors with one interface (:class:`SupervisorBase`: ``select(t, force_norm)``,
``reset()``, ``release()``, ``stop``, ``latched_at``, ``trigger``):

* :class:`Supervisor`: the timeline says which segment (mode, reference) is active at ``t``.
* :class:`IntentionSupervisor`: the human's intention read from ``‖f_h‖`` (Fig. 1, Remark 4:
  "human motion intention"): AIM when the human takes hold, the task (PIM on its trajectory,
  from the timeline) when they let go, with hysteresis and dwell times.

Whatever they say, the safety stop is forced as soon as the human force reaches the threshold,
``‖f_h‖ ≥ R``, and stays on (latched) until :meth:`SupervisorBase.release` (or ``reset``), or
a timed release ``release_after`` seconds after it latched (off by default). After a release
the supervisor chooses afresh; the controller's switch (a ϕ reset) makes the next mode start
bumpless, and a force still at or above ``R`` latches the stop again at once.

:attr:`SupervisorBase.trigger` says why the choice last changed (``"start"``, ``"timeline"``,
``"force ≥ R"``, ``"released"``, ``"timed release"``, ``"engage"``, ``"release"``); the
controller records it with each switch.
"""

from __future__ import annotations

import bisect
import math
from collections.abc import Sequence

from ftic.scenario.signals import TIME_TOLERANCE


class SupervisorBase:
    """What every supervisor has: the latched stop and its release.

    Args:
        R: force threshold [N] of the safety stop (``‖f_h‖ ≥ R``), ``inf`` to disable.
        stop: index of the law used for a force-triggered stop.
        release_after: seconds after which a latched stop releases itself; ``None`` (default):
            only :meth:`release` (or :meth:`reset`) releases it.

    Attributes:
        latched_at: time [s] the force triggered the stop, or ``None``.
        trigger: why the choice last changed (module docstring).
    """

    def __init__(self, R: float, stop: int, release_after: float | None = None) -> None:
        self.R = float(R)
        self.stop = int(stop)
        if release_after is not None and not release_after > 0:
            raise ValueError(f"release_after must be > 0 s, got {release_after}")
        self.release_after = None if release_after is None else float(release_after)
        self.latched_at: float | None = None
        self._latched = self.stop
        self.trigger = "start"

    def reset(self) -> None:
        """Forget the latched stop and any state: the next :meth:`select` starts afresh."""
        self.latched_at = None
        self.trigger = "start"

    def release(self) -> None:
        """Release a latched stop: the next :meth:`select` chooses as if it had not latched
        (a force still ``≥ R`` latches it again). No-op when nothing is latched."""
        if self.latched_at is not None:
            self.latched_at = None
            self.trigger = "released"

    def _still_latched(self, t: float) -> bool:
        """Whether the latch holds at ``t``; releases it if its ``release_after`` is over."""
        if self.latched_at is None:
            return False
        after = self.release_after
        if after is not None and t >= self.latched_at + after - TIME_TOLERANCE:
            self.latched_at = None
            self.trigger = "timed release"
            return False
        return True

    def _latch(self, t: float, law: int) -> int:
        self.latched_at = t
        self._latched = law
        self.trigger = "force ≥ R"
        return law

    def select(self, t: float, force_norm: float | None = None) -> int:
        """Index of the law to apply at ``t``, given the measured ``‖f_h‖`` [N] (``None``: no
        measurement this tick)."""
        raise NotImplementedError


class Supervisor(SupervisorBase):
    """Chooses the active law index at each tick from the timeline.

    Args:
        starts: start times [s] of the timeline's segments, increasing; law ``i`` is active on
            ``[starts[i], starts[i+1])``.
        R: force threshold [N] of the safety stop (``‖f_h‖ ≥ R``), ``inf`` to disable.
        stop: index of the law used for a force-triggered stop.
        is_stop: for each segment, whether it is itself a stop (SSM) segment; a force that
            triggers during one latches onto that segment's law rather than ``stop``.
        tolerance: times within this of a start [s] count as past it (floating-point ticks).
        release_after: timed release of a latched stop [s] (:class:`SupervisorBase`).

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
        release_after: float | None = None,
    ) -> None:
        super().__init__(R, stop, release_after)
        self.starts = [float(s) - tolerance for s in starts]
        self.is_stop = list(is_stop) if is_stop is not None else [False] * len(self.starts)
        self._enter_segment(-1)

    def reset(self) -> None:
        super().reset()
        self._enter_segment(-1)

    def _enter_segment(self, i: int) -> None:
        """Make ``i`` the current segment (``-1``: none), with the times ``[lo, hi)`` over which
        the timeline keeps choosing it."""
        self._segment = i
        if i < 0:
            self._lo, self._hi = math.inf, -math.inf  # no time is in it
        else:
            self._lo = self.starts[i] if i > 0 else -math.inf
            self._hi = self.starts[i + 1] if i + 1 < len(self.starts) else math.inf

    def select(self, t: float, force_norm: float | None = None) -> int:
        """Index of the law to apply at ``t``, given the measured ``‖f_h‖`` [N].

        ``force_norm=None`` means no force measurement this tick: only the timeline (and an
        earlier latch) decide.
        """
        below = not (force_norm is not None and force_norm >= self.R)  # NaN is below, too
        if self.latched_at is None and below and self._lo <= t < self._hi:
            return self._segment  # the common tick: the same segment, no stop
        if self.latched_at is not None and self._still_latched(t):
            return self._latched
        i = max(bisect.bisect_right(self.starts, t) - 1, 0)
        if not below:
            self._enter_segment(-1)  # after a release, the segment then current is entered afresh
            return self._latch(t, i if self.is_stop[i] else self.stop)
        if i != self._segment:
            if self._segment >= 0:
                self.trigger = "timeline"
            self._enter_segment(i)
        return i


class IntentionSupervisor(SupervisorBase):
    """Chooses between the task and AIM from the human force, with hysteresis and dwell times.

    State machine on ``f = ‖f_h‖`` at each tick (times are tick times):

    * in the task (law ``i`` of the timeline, PIM on its trajectory): when ``f > engage`` on
      every tick of ``[t₀, t]`` and ``t − t₀ ≥ dwell_engage`` (``t₀`` the first such tick), AIM
      (law ``aim``) is entered at ``t``; trigger ``"engage"``;
    * in AIM: when ``f < release`` on every tick of ``[t₀, t]`` and ``t − t₀ ≥ dwell_release``,
      the task is resumed at ``t``; trigger ``"release"``;
    * any tick that breaks the condition restarts its dwell, so a force chattering around a
      threshold faster than the dwell never switches; with ``release < engage`` a force between
      the two keeps the current mode (hysteresis);
    * ``f ≥ R``: the stop, forced and latched (:class:`SupervisorBase`), before all of the
      above. After a release the supervisor starts again in the task, its dwell timers reset.

    ``force_norm=None`` (no measurement this tick) changes nothing and advances no timer.

    Args:
        starts: start times [s] of the task's segments (laws ``0 … len(starts) − 1``).
        aim: index of the AIM law.
        engage, release: thresholds on ``‖f_h‖`` [N], ``0 < release < engage``.
        dwell_engage, dwell_release: dwell times [s], ``≥ 0``.
        R, stop, release_after: as :class:`SupervisorBase`.

    Attributes:
        engaged: whether AIM is chosen (the human holds the arm).
    """

    def __init__(
        self,
        starts: Sequence[float],
        aim: int,
        engage: float,
        release: float,
        dwell_engage: float,
        dwell_release: float,
        R: float,
        stop: int,
        release_after: float | None = None,
        tolerance: float = TIME_TOLERANCE,
    ) -> None:
        super().__init__(R, stop, release_after)
        if not 0 < release < engage:
            raise ValueError(f"need 0 < release < engage, got release {release}, engage {engage}")
        if not (dwell_engage >= 0 and dwell_release >= 0):
            raise ValueError("dwell times must be ≥ 0")
        self.starts = [float(s) - tolerance for s in starts]
        self.aim = int(aim)
        self.engage, self.release_threshold = float(engage), float(release)
        self.dwell_engage, self.dwell_release = float(dwell_engage), float(dwell_release)
        self.tolerance = tolerance
        self.engaged = False
        self._since: float | None = None  # first tick of the current run towards a switch

    def reset(self) -> None:
        super().reset()
        self.engaged = False
        self._since = None

    def release(self) -> None:
        if self.latched_at is not None:
            self.engaged, self._since = False, None
        super().release()

    def select(self, t: float, force_norm: float | None = None) -> int:
        if self.latched_at is not None:
            if self._still_latched(t):
                return self._latched
            self.engaged, self._since = False, None
        if force_norm is not None:
            if force_norm >= self.R:
                return self._latch(t, self.stop)
            if self.engaged:
                toward = force_norm < self.release_threshold
            else:
                toward = force_norm > self.engage
            if not toward:
                self._since = None
            else:
                if self._since is None:
                    self._since = t
                dwell = self.dwell_release if self.engaged else self.dwell_engage
                if t - self._since >= dwell - self.tolerance:
                    self.engaged = not self.engaged
                    self._since = None
                    self.trigger = "engage" if self.engaged else "release"
        if self.engaged:
            return self.aim
        return max(bisect.bisect_right(self.starts, t) - 1, 0)
