"""Is the search's object known anywhere? A search whose object is not installed here (it may
have been registered on the servers with register_object) cannot pre-check it locally, and a
misspelt id would otherwise be sent to the servers point by point, every point an error. So
before the first point is dispatched the driver asks the servers that are ready once: one
evaluate_grasp of the base pose, the joints as given (cheap: no closing). When every server
asked answers 'unknown object id ...', the search refuses to start with one line naming the
object id and the servers asked; any other answer (a collision, a quality, a failed or lost
request) lets the search go on, the servers' answers per point decide.

    probe = ObjectProbe(config, clients, log)   # clients: resolved name -> evaluate_grasp client
    refusal = probe.step(ready, now)            # every tick until probe.settled
"""

from __future__ import annotations

from collections.abc import Callable, Iterable

from sensor_msgs.msg import JointState

from grasp_quality.experiments.search import SearchConfig
from grasp_quality.model.locations import unknown_id_text
from grasp_quality_msgs.srv import EvaluateGrasp

from . import convert


class ObjectProbe:
    """One question per ready server: does it know `config.object`?"""

    def __init__(self, config: SearchConfig, clients: dict, log: Callable[[str, str], None]):
        self.config, self.clients, self.log = config, clients, log
        self.unknown = unknown_id_text("object", config.object)
        self.asked: dict = {}  # server -> future
        self.sent_at: float | None = None
        self.settled = False

    def request(self) -> EvaluateGrasp.Request:
        grid = self.config.grid
        req = EvaluateGrasp.Request(
            hand=self.config.hand, object=self.config.object, as_given=True, cone_edges=0
        )
        req.hand_pose = convert.pose_from_arrays(grid.base_position, grid.base_quaternion)
        req.joints = JointState(
            name=list(self.config.joints),
            position=[float(v) for v in self.config.joints.values()],
        )
        return req

    def forget(self) -> None:
        """Drop the questions still unanswered from their clients' pending requests."""
        for name, future in self.asked.items():
            if not future.done():
                self.clients[name].remove_pending_request(future)

    def step(self, ready: Iterable[str], now: float) -> str:
        """Ask the `ready` servers (first call with any ready), then wait for their answers;
        returns the refusal ('' while undecided or when the object is known somewhere)."""
        if self.settled:
            return ""
        if not self.asked:
            servers = [name for name in self.clients if name in set(ready)]
            if not servers:
                return ""  # no server yet: the run's server_wait applies
            self.sent_at = now
            for name in servers:
                self.asked[name] = self.clients[name].call_async(self.request())
            return ""
        expired = now - self.sent_at > self.config.request_timeout
        if not expired and not all(f.done() for f in self.asked.values()):
            return ""
        self.settled = True
        self.forget()
        answers = [
            f.result()
            for f in self.asked.values()
            if f.done() and not f.cancelled() and f.exception() is None
        ]
        if len(answers) == len(self.asked) and all(
            not a.success and self.unknown in a.message for a in answers
        ):
            return (
                f"{self.unknown}: not installed here, and the servers asked "
                f"({', '.join(self.asked)}) do not know it"
            )
        self.log("info", f"object '{self.config.object}' is known to the servers: searching")
        return ""


__all__ = ["ObjectProbe"]
