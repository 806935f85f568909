"""Client side of the suite's services and actions: what every caller (the evaluate_grasp CLI,
the tests, a user's own script) needs to get an answer reliably.

ROS 2 services have a discovery race (ros2/ros2#1253, ros2/rmw_fastrtps#418): a service can
receive a request before its response writer has matched the client's response reader, and
then the response is lost (rmw_fastrtps waits 100 ms for the match, then drops it). The client
saw the service as available, sent, and waits for ever. It happens right after discovery and on
a loaded machine. Two remedies, both here:

* `settle`: after a service or action server is first seen, spin a moment before the first
  request, so that discovery finishes on both sides;
* `call_service`: if no answer came within `resend_after`, send the same request again (the
  suite's services are idempotent: an evaluation or a registration asked twice gives the same
  answer, and the analyzer answers a registration it holds already at once), and take the first
  answer that arrives.

A caller that polls many services from a timer (the search driver) cannot spin in place:
`SettledServices` tells which of its clients have been ready for `DISCOVERY_SETTLE` seconds.
"""

from __future__ import annotations

import time
import weakref
from collections.abc import Callable, Mapping

from rclpy.client import Client

from grasp_quality.defaults import DISCOVERY_SETTLE, SERVICE_RESEND_AFTER


def settle(spin_once: Callable[[float], None], seconds: float = DISCOVERY_SETTLE) -> None:
    """Spin (`spin_once(timeout_s)`) for `seconds` so that a just-discovered service's
    endpoints finish matching this client's."""
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        spin_once(min(0.02, max(deadline - time.monotonic(), 0.0)))


def call_service(
    client: Client,
    request: object,
    timeout: float,
    spin_once: Callable[[float], None],
    resend_after: float = SERVICE_RESEND_AFTER,
) -> object | None:
    """The response to `request` from rclpy service `client`, sending it again every
    `resend_after` s without an answer (a lost response, see the module doc); None when no
    answer came within `timeout` s. `spin_once(timeout_s)` spins the client's node once."""
    start = time.monotonic()
    deadline = start + timeout
    futures = [client.call_async(request)]
    next_send = start + resend_after
    while True:
        for f in futures:
            if f.done():
                for other in futures:
                    if other is not f and not other.done():
                        client.remove_pending_request(other)
                return f.result()
        now = time.monotonic()
        if now >= deadline:
            for f in futures:
                client.remove_pending_request(f)
            return None
        if now >= next_send:
            futures.append(client.call_async(request))
            next_send = now + resend_after
        spin_once(min(0.02, max(deadline - now, 0.0)))


__all__ = ["settle", "call_service"]


class SettledServices:
    """Which clients have been ready (`service_is_ready`) without a break for `seconds`.

    The time a client was first seen ready is kept per client object, so one tracker shared by
    the runs of a long-lived node (the action server's goals) settles each server once."""

    def __init__(self, seconds: float = DISCOVERY_SETTLE) -> None:
        self.seconds = float(seconds)
        self._since: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()

    def __call__(self, clients: Mapping[str, Client], now: float | None = None) -> set[str]:
        """Names of `clients` ready and settled at `now` (time.monotonic())."""
        now = time.monotonic() if now is None else now
        out = set()
        for name, client in clients.items():
            if not client.service_is_ready():
                self._since.pop(client, None)
                continue
            since = self._since.setdefault(client, now)
            if now - since >= self.seconds:
                out.add(name)
        return out
