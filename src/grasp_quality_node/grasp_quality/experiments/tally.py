"""The running tally of a grasp search and its summary text (no ROS here).

`SearchTally` counts the settled grid points by `RecordStatus`, the force-closure ones, keeps the
best grasp (the highest `objective` among the force-closure points, ties by epsilon, then
volume; epsilon by default, the paper's), the request round trips and the answers per server,
and writes the summary that `grasp_search` prints and the action server logs::

    tally = SearchTally(total=len(grid), servers=["/evaluate_grasp"])
    tally.add(index, RecordStatus.EVALUATED, force_closure=True, epsilon=0.2, volume=0.01,
              server="/evaluate_grasp", latency=0.05)     # -> True: a new best
    print(tally.summary(title, grid, lost={...}, duplicates=0, bag="bags/x (12 messages)"))
"""

from __future__ import annotations

import statistics
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

from grasp_quality.defaults import DEFAULT_OBJECTIVE
from grasp_quality.status import RecordStatus


@dataclass(frozen=True)
class Best:
    """The best grasp so far: its grid index, epsilon and volume (the paper's measures), and
    the value of the search's objective there (epsilon itself by default)."""

    index: int
    epsilon: float
    volume: float
    score: float


class SearchTally:
    """Counts, best grasp and timings of one search.

    total : grid points of the search (proposed or not); servers : names of the evaluation
    servers (answers are counted per name). Times are `time.monotonic()` seconds.
    """

    def __init__(
        self,
        total: int,
        servers: Sequence[str] = (),
        *,
        started: float | None = None,
        objective: str = DEFAULT_OBJECTIVE,
    ):
        self.total = int(total)
        self.objective = str(objective)
        self.counts = {status: 0 for status in RecordStatus}
        self.force_closure = 0
        self.best: Best | None = None
        self.latencies: list[float] = []
        self.per_server = {name: 0 for name in servers}
        self.started = time.monotonic() if started is None else float(started)
        self.precheck_time = 0.0  # seconds spent pre-checking
        self.first_sent: float | None = None  # the evaluation phase: first request ...
        self.last_answer: float | None = None  # ... to last answer

    @property
    def done(self) -> int:
        """Grid points settled (recorded) so far."""
        return sum(self.counts.values())

    def sent(self, now: float) -> None:
        """A request went out at `now`."""
        if self.first_sent is None:
            self.first_sent = now

    def add(
        self,
        index: int,
        status: RecordStatus,
        *,
        force_closure: bool = False,
        epsilon: float = 0.0,
        volume: float = 0.0,
        server: str = "",
        latency: float | None = None,
        now: float | None = None,
        score: float | None = None,
    ) -> bool:
        """Count one settled grid point. A server's answer gives `server`, its round trip
        `latency` (s) and the time `now` it arrived, and `score` the objective's value there
        (None: epsilon). True when it is the new best grasp (evaluated, force closure,
        (score, epsilon, volume) above the best so far)."""
        status = RecordStatus(status)
        self.counts[status] += 1
        if server:
            self.per_server[server] = self.per_server.get(server, 0) + 1
        if latency is not None:
            self.latencies.append(float(latency))
        if now is not None:
            self.last_answer = now
        if status != RecordStatus.EVALUATED or not force_closure:
            return False
        self.force_closure += 1
        score = float(epsilon if score is None else score)
        b = self.best
        if b is None or (score, epsilon, volume) > (b.score, b.epsilon, b.volume):
            self.best = Best(int(index), float(epsilon), float(volume), score)
            return True
        return False

    def summary(
        self,
        title: str,
        grid: Sequence,
        *,
        interrupted: bool = False,
        aborted: str = "",
        cancelled: bool = False,
        lost: Mapping[str, int] | None = None,
        duplicates: int = 0,
        bag: str = "",
        now: float | None = None,
    ) -> str:
        """The summary, several lines: points settled, counts, force closure and the best grasp
        (pose from `grid`, a PoseGrid), answers and losses per server (`lost`: name -> requests
        lost; None before dispatching started), wall time and rates, and the `bag` line."""
        n = self.total
        c = self.counts
        coll, err, ev = c[RecordStatus.COLLISION], c[RecordStatus.ERROR], c[RecordStatus.EVALUATED]
        wall = (time.monotonic() if now is None else now) - self.started
        lines = [title]
        if interrupted or aborted or cancelled:
            what = (
                "INTERRUPTED"
                if interrupted
                else "CANCELLED"
                if cancelled
                else "ABORTED: " + aborted
            )
            lines.append(f"  {what}: {self.done} of {n} points settled")
        lines.append(
            f"  points {n}: valid {n - coll - err} (clear of the object), collision "
            f"{coll}, evaluated {ev}, errors {err}"
        )
        if self.best is not None:
            b = self.best
            point = grid[b.index]
            values = ", ".join(f"{k}={v:+.4f}" for k, v in zip(point.coordinates, point.values))
            p, q = point.position, point.quaternion
            by = ""  # the default objective is epsilon itself, given below
            if self.objective != DEFAULT_OBJECTIVE:
                by = f"best {self.objective} {b.score:.4g}: "
            lines.append(
                f"  force closure {self.force_closure}; {by}best epsilon {b.epsilon:.4f}, volume "
                f"{b.volume:.4f} at grid point {b.index} ({values}): position "
                f"[{p[0]:.5f}, {p[1]:.5f}, {p[2]:.5f}] m, orientation "
                f"[{q[0]:.4f}, {q[1]:.4f}, {q[2]:.4f}, {q[3]:.4f}]"
            )
        else:
            lines.append(f"  force closure {self.force_closure}; best epsilon 0 (none)")
        if lost is not None:
            servers = "; ".join(
                f"{name} {self.per_server.get(name, 0)} answers, {lost.get(name, 0)} lost"
                for name in self.per_server
            )
            lines.append(f"  servers: {servers}; duplicates dropped {duplicates}")
        rt = (
            f", request round trip median {statistics.median(self.latencies) * 1e3:.0f} ms"
            if self.latencies
            else ""
        )
        rate = f", {ev / wall:.2f} evaluated points/s" if wall > 0 else ""
        lines.append(f"  wall time {wall:.1f} s (pre-check {self.precheck_time:.2f} s){rate}{rt}")
        if (
            self.first_sent is not None
            and self.last_answer is not None
            and self.last_answer > self.first_sent
        ):
            phase = self.last_answer - self.first_sent
            lines.append(
                f"  evaluation phase {phase:.2f} s (first request to last answer): "
                f"{sum(self.per_server.values()) / phase:.2f} answers/s"
            )
        if bag:
            lines.append(f"  bag: {bag}")
        return "\n".join(lines)


__all__ = ["Best", "SearchTally"]
