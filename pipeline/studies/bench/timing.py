"""Timing: repeated runs, spread round-robin over a sweep, and their medians."""
import dataclasses
import math
import statistics


#: Short runs of ours are repeated until they add up to this, s (at most OURS_MAX_RUNS runs).
OURS_MIN_TOTAL_S = 0.25

OURS_MAX_RUNS = 25


@dataclasses.dataclass
class Point:
    """One (method, tolerance) point of a sweep: its scored row and how to time it again.

    ``row["seconds_all"]`` holds the first run's time; :func:`time_rounds` adds the others and
    sets ``seconds`` (median), ``seconds_min`` and ``runs``.
    """

    row: dict
    signals: dict
    again: object  # callable() -> seconds of one more run
    project: bool

    def planned_runs(self, repeats):
        """Timed runs in all: :func:`run_repeats`; ours' runs of a few ms also until they add
        up to :data:`OURS_MIN_TOTAL_S` (at most :data:`OURS_MAX_RUNS`), because a 5 ms run's
        median of 5 is at the mercy of the machine. A failed run (not ``valid``) is timed once:
        its time is on no front."""
        first = self.row["seconds_all"][0]
        if not self.row.get("valid", True):
            return 1
        n = run_repeats(first, repeats)
        if self.project:
            n = max(n, min(OURS_MAX_RUNS, math.ceil(OURS_MIN_TOTAL_S / max(first, 1e-9))))
        return n


def time_rounds(points, repeats):
    """Time every point again, round-robin over the points, and set their medians.

    Round k runs each point that still wants a k-th run, so the runs of one point are spread
    over the whole sweep: a slow spell of the machine lands on one run of many points, not on
    all the runs of one (medians of back-to-back repeats move with the machine's slow spells).
    """
    wanted = [pt.planned_runs(repeats) for pt in points]
    for k in range(1, max(wanted, default=1)):
        for pt, n in zip(points, wanted):
            if k < n:
                pt.row["seconds_all"].append(pt.again())
    return set_medians(points)


def set_medians(points):
    """Set ``seconds`` (median), ``seconds_min`` and ``runs`` of each point from its ``seconds_all``."""
    for pt in points:
        times = pt.row["seconds_all"]
        pt.row.update(seconds=statistics.median(times), seconds_min=min(times), runs=len(times))
    return points


def run_repeats(first_s, repeats):
    """Runs of a configuration whose first run took ``first_s``: all ``repeats`` when fast,
    3 under 2 s, 1 beyond (the scipy runs of seconds, tens of times ours: one run's noise moves
    no speed-up's order)."""
    if first_s < 0.5:
        return max(1, repeats)
    if first_s < 2.0:
        return min(max(1, repeats), 3)
    return 1
