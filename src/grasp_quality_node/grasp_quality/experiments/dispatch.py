"""Hands grid points (or any work items, by index) to evaluation servers exactly once.

`Dispatcher` (no ROS here) decides which grid point goes to which server, retries the requests of
a server that stops answering and guarantees that each point gets exactly one result, however
late or duplicated the answers are. The grid search node (grasp_quality_node.search_node) drives
it with its service clients; the pose grid itself is grasp_quality.experiments.grid.
"""

from __future__ import annotations

import itertools
import math
from collections import deque
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field

from grasp_quality.errors import GraspInputError


@dataclass
class Attempt:
    """One request in flight: grid point `index` sent to `server` as its `number`-th attempt."""

    id: int
    index: int
    server: str
    number: int
    sent: float
    deadline: float


@dataclass
class _Server:
    name: str
    outstanding: dict = field(default_factory=dict)  # attempt id -> Attempt
    blocked_until: float = -math.inf  # not used before this time (timed out)
    lost: int = 0  # requests that timed out or were dropped
    answered: int = 0
    strikes: int = 0  # losses since its last answer


class Dispatcher:
    """Hands grid point indices to servers; every index ends with exactly one result.

    servers : names of the evaluation servers (e.g. service names).
    in_flight : requests outstanding per server at most.
    timeout : seconds after which an unanswered request counts as lost: its point goes back to
      the front of the queue, for a server that has not lost it when one is free (else the same
      one later), and the server gets no new work for `timeout` seconds, doubling with every
      further loss until it answers again (a dead server that still looks alive, as a killed
      DDS participant does until its lease expires, is probed ever more rarely).
    retries : how many times a point may be re-sent after lost attempts; a point whose
      1 + retries attempts are all lost gets a final failure (`failed`).
    The caller: `assign(now, ready)` -> attempts to send; `answered(attempt_id, now)` -> True when
    this answer is the point's result (record it), False when it is late or a duplicate (drop
    it); `lost(attempt_id, now)` when a send fails or the server vanished; `expire(now)` now
    and then. `finished` when every point has its result or failed.
    """

    def __init__(
        self,
        indices: Iterable[int],
        servers: Sequence[str],
        *,
        in_flight: int = 2,
        timeout: float = 30.0,
        retries: int = 3,
    ):
        if not servers:
            raise GraspInputError("no evaluation servers given")
        if len(set(servers)) != len(servers):
            raise GraspInputError(f"servers given twice in {list(servers)}")
        if int(in_flight) < 1:
            raise GraspInputError(f"in_flight {in_flight} must be at least 1")
        if not timeout > 0:
            raise GraspInputError(f"request timeout {timeout} must be positive")
        if int(retries) < 0:
            raise GraspInputError(f"retries {retries} must be 0 or more")
        self.in_flight = int(in_flight)
        self.timeout = float(timeout)
        self.retries = int(retries)
        self.servers = {name: _Server(name) for name in servers}
        self._order = list(servers)  # round-robin order among equally loaded servers
        self._indices = tuple(int(i) for i in indices)
        self._queue = deque(self._indices)
        self._total = len(self._queue)
        if len(set(self._queue)) != self._total:
            raise GraspInputError("grid indices given twice")
        self._attempts: dict[int, Attempt] = {}  # id -> attempt, every attempt ever made
        self._tries: dict[int, int] = {}  # index -> attempts made
        self._open: dict[int, set] = {}  # index -> ids of its attempts in flight
        self._lost_on: dict[int, set] = {}  # index -> servers that lost it
        self.results: dict[int, int] = {}  # index -> attempt id of its result
        self.failed: dict[int, str] = {}  # index -> why it has no result
        self.duplicates = 0  # answers dropped (late or repeated)
        self._ids = itertools.count()

    def add(self, indices: Iterable[int]) -> None:
        """More work: `indices` (none seen before) join the end of the queue, e.g. the next
        points a search strategy proposes. `finished` is False again until they are settled."""
        new = tuple(int(i) for i in indices)
        if len(set(new)) != len(new) or set(new) & set(self._indices):
            raise GraspInputError("grid indices given twice")
        self._indices += new
        self._queue.extend(new)
        self._total += len(new)

    # state ---------------------------------------------------------------------------------
    @property
    def total(self) -> int:
        return self._total

    @property
    def done(self) -> int:
        return len(self.results) + len(self.failed)

    @property
    def finished(self) -> bool:
        return self.done == self._total

    @property
    def outstanding(self) -> int:
        return sum(len(s.outstanding) for s in self.servers.values())

    def attempt(self, attempt_id: int) -> Attempt:
        return self._attempts[attempt_id]

    def _settled(self, index: int) -> bool:
        return index in self.results or index in self.failed

    # scheduling ----------------------------------------------------------------------------
    def assign(self, now: float, ready: Iterable[str] | None = None) -> list[Attempt]:
        """New attempts to send now: least-loaded first among the `ready` servers (all when
        None) that are not blocked, at most `in_flight` each; ties in round-robin order."""
        ready = set(self.servers if ready is None else ready)
        out = []
        while self._queue:
            usable = [
                s
                for s in (self.servers[n] for n in self._order)
                if s.name in ready
                and s.blocked_until <= now
                and len(s.outstanding) < self.in_flight
            ]
            if not usable:
                break
            index = self._queue[0]
            if self._settled(index):  # answered late while it waited for a retry
                self._queue.popleft()
                continue
            fresh = [s for s in usable if s.name not in self._lost_on.get(index, ())]
            server = min(fresh or usable, key=lambda s: len(s.outstanding))  # first of ties
            self._order.remove(server.name)  # ... goes last
            self._order.append(server.name)
            self._queue.popleft()
            number = self._tries.get(index, 0) + 1
            self._tries[index] = number
            a = Attempt(next(self._ids), index, server.name, number, now, now + self.timeout)
            self._attempts[a.id] = a
            server.outstanding[a.id] = a
            self._open.setdefault(index, set()).add(a.id)
            out.append(a)
        return out

    def answered(self, attempt_id: int, now: float | None = None) -> bool:
        """An answer to attempt `attempt_id` arrived. True: it is its point's one result."""
        a = self._attempts[attempt_id]
        server = self.servers[a.server]
        server.outstanding.pop(a.id, None)
        server.answered += 1
        server.strikes = 0
        server.blocked_until = -math.inf  # it answers again: use it again
        self._open.get(a.index, set()).discard(a.id)
        if self._settled(a.index):
            self.duplicates += 1
            return False
        self.results[a.index] = a.id
        return True

    def lost(
        self, attempt_id: int, now: float, reason: str = "no answer", *, block: bool = True
    ) -> None:
        """Attempt `attempt_id` will not be answered (timed out, send failed, server gone)."""
        a = self._attempts[attempt_id]
        server = self.servers[a.server]
        if server.outstanding.pop(a.id, None) is None:
            return  # already answered or already given up
        server.lost += 1
        self._lost_on.setdefault(a.index, set()).add(a.server)
        if block:
            server.strikes += 1
            server.blocked_until = now + self.timeout * 2 ** min(server.strikes - 1, 6)
        self._open.get(a.index, set()).discard(a.id)
        if self._settled(a.index) or self._open.get(a.index):
            return  # has its result, or another attempt is in flight
        if self._tries.get(a.index, 0) > self.retries:
            self.failed[a.index] = (
                f"{reason}: {self._tries[a.index]} attempts lost (last on {a.server})"
            )
        else:
            self._queue.appendleft(a.index)  # retry first, on whichever server is free

    def server_gone(self, name: str, now: float) -> list[Attempt]:
        """Server `name` vanished: its outstanding attempts are lost (retried elsewhere)."""
        gone = list(self.servers[name].outstanding.values())
        for a in gone:
            self.lost(a.id, now, f"server {name} went away")
        return gone

    def expire(self, now: float) -> list[Attempt]:
        """Attempts past their deadline: marked lost (their points re-queued or failed)."""
        late = [
            a for s in self.servers.values() for a in s.outstanding.values() if a.deadline <= now
        ]
        for a in late:
            self.lost(a.id, now, f"no answer from {a.server} within {self.timeout:g} s")
        return late

    def fail_all(self, reason: str) -> list[int]:
        """Give every point without a result its final failure (e.g. no server left); the
        attempts in flight are forgotten. Returns the indices failed now."""
        now = [i for i in self._indices if not self._settled(i)]
        for i in now:
            self.failed[i] = reason
        self._queue.clear()
        for s in self.servers.values():
            s.outstanding.clear()
        self._open.clear()
        return now

    def fail(self, index: int, reason: str) -> None:
        """Give point `index` its final failure without asking a server (e.g. bad input)."""
        if not self._settled(index):
            self.failed[index] = reason
            try:
                self._queue.remove(index)
            except ValueError:
                pass


__all__ = ["Attempt", "Dispatcher"]
