"""Closing the fingers onto the object (Miller & Allen 1999, section 3.2).

For each finger the caller's configuration fixes every joint up to the finger's closing joint;
closing moves the closing joint from its open value (its lower limit unless the caller gives one;
its upper limit for a finger whose profile says `closes_toward: lower`) toward the other limit,
mimic (coupled) joints following, and stops at the first value at which one of the links it
moves comes within `tolerance` of the object. The links it moves are `Finger.links`: the subtrees
of the closing joint and of every joint that mimics it, in this finger or in another one (a
mimic-coupled jaw stops the closing as soon as it touches, so no link ends inside the object).
The search is bracketed:

1. advancement: from a sample at distance d (per moving link L: d_L, and V_L a bound on the speed
   of any point of L per unit of the closing parameter), step by min_L (0.9 d_L + overshoot)/V_L.
   Far from the object that is conservative advancement (0.9 d/V: no point can reach the
   surface); close to it, the `overshoot` term (default min(10 tolerance, half the thinnest moving
   shape), 1 mm for the Barrett and DLR hands at 0.1 mm tolerance) lets a step carry a link at
   most `overshoot` past the surface, which brackets the contact in a few steps. A link can
   therefore not pass through a thin object: after a step across a surface it still intersects
   the object and fcl reports 0. (What a step can miss: an object corner clipped by less than
   `overshoot` on the way; overshoot=0 is pure conservative advancement, slower.)
2. bisection on [last free sample, first intersecting sample] until a sample has
   0 < distance <= tolerance.
Distances are queried lazily: between queries a link's distance is bounded below by
d_L - V_L |dt|; a link is queried only when that bound could make it touch or limit the step.
On a fine mesh (one with half-space bounds, collision.py) a link whose bound exceeds
`BOUND_STEP_DISTANCE` is not queried at all: it steps by its bound, a smaller step than its
exact distance would allow (still conservative). That changes where in the tolerance band a
finger stops, which the contact regions do not depend on (regions.py: a collapsed region sits at
the link's nearest point of the surface, not at the band's middle). Nor is one at the end: its
reported final distance (`FingerClosing.distances`) is then its bound. Typical cost: 10-20
samples per finger, 1-2 fcl distance queries per sample.

Breakaway (Barrett): when the links before the coupled joint (the proximal link) touch first, the
closing joint stops and the coupled joint (the first joint after the closing joint in the finger
that mimics it) keeps closing alone, from its coupled value up to its own upper limit, until its
links touch. When a link after the coupled joint touches first, the finger stops. A finger that
touches nothing ends at its limit. Fingers are independent and close in turn: links do not
collide with one another (no self-collision in this model), only with the object.

Speed bounds: for a link L moved by driven joints k (rate r_k = dq_k/dt, mimic multipliers
multiplied along), |v_p| <= sum_k |r_k| R_k, with R_k for a revolute joint the sum of the
(configuration-invariant) distances between the frame origins from joint k down to L plus L's
radius about its own origin (for a prismatic joint 1; a prismatic joint between k and L adds its
travel). The bound holds over the whole sweep, so it is computed once per finger phase.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field

import numpy as np
import trimesh

from grasp_quality import validate
from grasp_quality.contact.collision import (
    ZERO_DISTANCE,
    CollisionScene,
    build_scene,
    link_distance,
    link_lower_bound,
)
from grasp_quality.defaults import DEFAULT_CONTACT_TOLERANCE
from grasp_quality.errors import GraspInputError
from grasp_quality.model.hand import Hand, follower_value, full_joint_values, link_poses
from grasp_quality.model.shapes import SPHERE
from grasp_quality.status import FingerStatus

CONTACT, LIMIT, BLOCKED, STALLED = (
    FingerStatus.CONTACT,
    FingerStatus.LIMIT,
    FingerStatus.BLOCKED,
    FingerStatus.STALLED,
)
MAX_STEPS = 400  # advancement + bisection samples per phase (a safety net)
#: m: a link whose half-space lower bound is above this steps by the bound, without an exact
#: distance (fcl's distance to a fine mesh costs milliseconds when the link is that far)
BOUND_STEP_DISTANCE = 0.01


@dataclass(frozen=True)
class FingerClosing:
    finger: str
    status: FingerStatus
    closing_joint: str
    closing_value: float  # final value of the closing joint
    touching: tuple[str, ...]  # links within tolerance of the object at the end
    breakaway: bool  # the coupled joint closed alone after the proximal stop
    coupled_joint: str | None  # the breakaway joint (None without breakaway)
    # final distance (m) of each of the finger's links: exact up to BOUND_STEP_DISTANCE, a
    # lower bound above it (a far link on a fine mesh is not queried)
    distances: Mapping[str, float] = field(default_factory=dict)
    samples: int = 0  # configurations evaluated (each: one distance per link)

    @property
    def at_limit(self) -> bool:
        return self.status == LIMIT


@dataclass(frozen=True)
class CoupledGap:
    """A coupled part of a finger left short of the object: the closing stopped when links of
    one other part touched (a mimic-coupled jaw stops with its first contact, so a jaw off
    centre leaves the other one open). finger : the finger; touching : the links that touch;
    joint : the joint whose own links (its subtree) touch nothing; link : the nearest of them;
    distance : its final distance, m."""

    finger: str
    touching: tuple[str, ...]
    joint: str
    link: str
    distance: float

    def describe(self) -> str:
        """One clause for a message: what stopped, and how far the coupled part ended."""
        return (
            f"finger '{self.finger}' stopped when {', '.join(self.touching)} touched; coupled "
            f"link {self.link} (joint {self.joint}) ended {self.distance * 1e3:.3g} mm from the "
            f"object"
        )


def coupled_gaps(
    hand: Hand,
    info: Mapping[str, FingerClosing],
    distance: Callable[[str], float],
    tolerance: float,
) -> tuple[CoupledGap, ...]:
    """The coupled part left short of the object, per finger of `info` (close_fingers) whose
    closing stopped at a contact (CONTACT or BLOCKED).

    The closing joint and each joint that mimics it move their own subtrees; a part is such a
    subtree inside no other's (a jaw; not a distal link inside its finger), with geometry.
    `distance(link)` is a link's distance to the object at the final joints of every finger
    (m, exact; not `FingerClosing.distances`, which are a finger's before the next fingers
    closed, and lower bounds for far links on fine meshes). When exactly one part touches
    (within `tolerance`), the nearest other part is left short; when two or more touch, the
    closing did its work (a part that never touches, a guide link, is no gap)."""
    out = []
    for f in hand.fingers:
        fc = info.get(f.name)
        if fc is None or fc.status not in (CONTACT, BLOCKED):
            continue
        mine = set(f.links)
        parts = {
            j: tuple(ln for ln in hand.subtree_links(j) if ln in mine and hand.links[ln].shapes)
            for j in (f.closing_joint, *hand.followers(f.closing_joint))
        }
        roots: dict[frozenset, str] = {}  # links -> the first joint moving them as a part
        for j, links in parts.items():
            if links and not any(set(links) < set(other) for other in parts.values()):
                roots.setdefault(frozenset(links), j)
        if len(roots) < 2:
            continue
        d = {ln: distance(ln) for links in roots for ln in links}
        touching = [links for links in roots if any(d[ln] <= tolerance for ln in links)]
        if len(touching) != 1:
            continue
        rest = [(min(d[ln] for ln in links), links) for links in roots if links not in touching]
        gap, links = min(rest, key=lambda r: r[0])
        near = min(links, key=lambda ln: d[ln])
        touched = tuple(ln for ln in f.links if ln in touching[0] and d[ln] <= tolerance)
        out.append(CoupledGap(f.name, touched, roots[links], near, float(gap)))
    return tuple(out)


# ---------------------------------------------------------------------------------------------
# geometry helpers


def _link_radius(hand: Hand, link: str) -> float:
    """max |p| over the link's geometry, in its own frame."""
    r = 0.0
    for s in hand.links[link].shapes:
        if s.kind == SPHERE:
            r = max(r, float(np.linalg.norm(s.origin[:3, 3])) + s.radius)
        else:
            r = max(r, float(np.max(np.linalg.norm(s.points_in_link(), axis=1))))
    return r


def _thinnest(hand: Hand, links) -> float:
    t = math.inf
    for ln in links:
        for s in hand.links[ln].shapes:
            if s.kind == SPHERE:
                t = min(t, 2 * s.radius)
            else:
                t = min(t, float(np.min(s.mesh.extents)))
    return t


def _path_joints(hand: Hand, link: str) -> list[str]:
    """Joints from the base down to `link`, base first."""
    path = []
    cur = link
    while cur in hand.parent_joint:
        j = hand.parent_joint[cur]
        path.append(j)
        cur = hand.joints[j].parent
    return path[::-1]


def _rates(hand: Hand, driver: str) -> dict[str, float]:
    """d q_j / d q_driver for the driver and its mimic followers."""
    rates = {driver: 1.0}
    for n in hand.followers(driver):
        lead, mult, _ = hand.joints[n].mimic
        rates[n] = rates.get(lead, 0.0) * mult
    return rates


def _speed_bound(
    hand: Hand, link: str, rates: Mapping[str, float], values: Mapping[str, float]
) -> float:
    path = _path_joints(hand, link)
    rho = _link_radius(hand, link)
    V = 0.0
    for i, jn in enumerate(path):
        r = rates.get(jn, 0.0)
        if r == 0.0:
            continue
        j = hand.joints[jn]
        if j.type == "prismatic":
            V += abs(r)
            continue
        R = rho
        for m in path[i + 1 :]:
            jm = hand.joints[m]
            R += float(np.linalg.norm(jm.origin[:3, 3]))
            if jm.type == "prismatic":
                R += max(abs(jm.lower), abs(jm.upper), abs(values.get(m, 0.0)))
        V += abs(r) * R
    return V


class _Sweep:
    """Poses and distances of the links moved by one driven joint, as a function of its value."""

    def __init__(
        self,
        hand: Hand,
        scene: CollisionScene,
        pose: np.ndarray,
        values: dict[str, float],
        driver: str,
        links: tuple[str, ...],
    ):
        self.hand, self.scene, self.pose = hand, scene, pose
        self.values = dict(values)
        self.driver = driver
        self.rates = _rates(hand, driver)
        self.t0 = self.values[driver]
        self.followers = hand.followers(driver)  # each after the joint it mimics
        poses = link_poses(hand, self.values)
        moving = set(links)
        # joints to recompute: those whose child is a moving link (parents first)
        self.joints = [n for n in hand.joint_order if hand.joints[n].child in moving]
        self.fixed = {n: pose @ T for n, T in poses.items()}
        self.links = tuple(ln for ln in links if hand.links[ln].shapes)
        self.V = {
            ln: max(_speed_bound(hand, ln, self.rates, self.values), 1e-12) for ln in self.links
        }
        self.samples = 0
        # link -> (t, distance at t, whether exact: else a lower bound from the proxy)
        self.last: dict[str, tuple[float, float, bool]] = {}
        self.proxy = scene.proxy is not None

    def _poses(self, t: float) -> dict[str, np.ndarray]:
        P = dict(self.fixed)
        hand = self.hand
        # the driver at t and its followers by their couplings, within their limits (a
        # closes_with joint stops at its limit while the driver goes on): the values that
        # full_joint_values returns, so the poses checked are the poses reported
        driven = {self.driver: t}
        for n in self.followers:
            j = hand.joints[n]
            driven[n] = follower_value(j, driven[j.mimic[0]])
        for n in self.joints:
            j = hand.joints[n]
            q = driven[n] if n in driven else self.values.get(n, 0.0)
            P[j.child] = P[j.parent] @ j.transform(q)
        return P

    def bound(self, ln: str, t: float) -> float:
        """Lower bound of link `ln`'s distance at t from its last distance (Lipschitz)."""
        t1, d1, _ = self.last[ln]
        return d1 - self.V[ln] * abs(t - t1) if t != t1 else d1

    def sample(self, t: float, tolerance: float, overshoot: float | None):
        """Distances at t, exact where they matter, lower bounds elsewhere.

        Every link whose bound is <= tolerance is queried (it may touch or intersect). With
        `overshoot` given (advancement), links are then queried in order of the step their bound
        allows, until no unqueried link could limit the step; a link whose half-space bound is
        above BOUND_STEP_DISTANCE steps by that bound unqueried. Returns (values, step) with
        step the advancement step min_L (0.9 d_L + overshoot) / V_L, d_L the exact distance or
        the bound (inf when overshoot is None).
        """
        self.samples += 1
        P = None
        vals: dict[str, float] = {}
        exact: set[str] = set()

        def poses():
            nonlocal P
            if P is None:
                P = self._poses(t)
            return P

        def query(ln):
            d = link_distance(self.scene, ln, poses()[ln])
            self.last[ln] = (t, d, True)
            vals[ln] = d
            exact.add(ln)

        def tighten(ln):
            """The proxy's bound where it is tighter (never an exact value: see collision.py)."""
            b = link_lower_bound(self.scene, ln, poses()[ln])
            if b > vals[ln]:
                vals[ln] = b
                self.last[ln] = (t, b, False)

        for ln in self.links:
            if ln not in self.last:
                if not self.proxy:
                    query(ln)
                    continue
                vals[ln] = -math.inf
                tighten(ln)
            else:
                vals[ln] = self.bound(ln, t)
                if vals[ln] <= tolerance and self.proxy:
                    tighten(ln)
            if vals[ln] <= tolerance:
                query(ln)
        if overshoot is None:
            return vals, math.inf

        def step_of(ln):
            return (0.9 * max(vals[ln], 0.0) + overshoot) / self.V[ln]

        # the step is min over every link of step_of(its exact distance): a link is left
        # unqueried only when a lower bound shows it cannot set it
        best = min((step_of(ln) for ln in exact), default=math.inf)
        for ln in sorted((ln for ln in self.links if ln not in exact), key=step_of):
            if step_of(ln) >= best:
                break
            if self.proxy:
                tighten(ln)
                if step_of(ln) >= best:
                    continue
                if vals[ln] > BOUND_STEP_DISTANCE:  # far: the bound sets the step
                    best = step_of(ln)
                    continue
            query(ln)
            best = min(best, step_of(ln))
        return vals, best

    def final(self, t: float) -> dict[str, float]:
        """Every link's distance at t: exact, except that a link whose half-space bound there
        exceeds BOUND_STEP_DISTANCE keeps that bound (it touches nothing; on a fine mesh an
        exact query costs milliseconds). Queries only what is not known at t."""
        out, P = {}, None
        for ln in self.links:
            t1, d1, known = self.last.get(ln, (None, None, False))
            if t1 == t and (known or d1 > BOUND_STEP_DISTANCE):
                out[ln] = d1
                continue
            if P is None:
                P = self._poses(t)
            if self.proxy:
                b = link_lower_bound(self.scene, ln, P[ln])
                if b > BOUND_STEP_DISTANCE:
                    out[ln] = b
                    self.last[ln] = (t, b, False)
                    continue
            out[ln] = link_distance(self.scene, ln, P[ln])
            self.last[ln] = (t, out[ln], True)
        return out


def _search(sw: _Sweep, t_end: float, tolerance: float, overshoot: float, sign: float = 1.0):
    """First driver value from t0 toward t_end (sign +1: increasing, -1: decreasing) with a
    moving link within tolerance (see module doc). Returns (t, exact distances at t, status)."""
    t = sw.t0
    if not sw.links:  # nothing to touch with: straight to the limit
        return (max(t, t_end) if sign > 0 else min(t, t_end)), {}, LIMIT
    D, step = sw.sample(t, tolerance, overshoot)
    t, status = _advance(sw, t, D, step, t_end, tolerance, overshoot, sign)
    return t, sw.final(t), status


def _advance(sw, t, D, step, t_end, tolerance, overshoot, sign=1.0):
    dmin = min(D.values(), default=math.inf)
    if dmin <= tolerance:
        return t, BLOCKED
    if sign * (t_end - t) <= 0:
        return t, LIMIT
    steps = 0
    while True:
        steps += 1
        if steps > MAX_STEPS:
            return t, STALLED
        p = min(t_end, t + step) if sign > 0 else max(t_end, t - step)
        Dp, step_p = sw.sample(p, tolerance, overshoot)
        m = min(Dp.values())
        if ZERO_DISTANCE < m <= tolerance:
            return p, CONTACT
        if m > tolerance:
            if p == t_end:
                return p, LIMIT
            t, step = p, step_p
            continue
        # p intersects: bisection between t (free) and p
        lo, hi = t, p
        while True:
            steps += 1
            mid = 0.5 * (lo + hi)
            if steps > MAX_STEPS or not (min(lo, hi) < mid < max(lo, hi)):
                return lo, STALLED
            Dm, _ = sw.sample(mid, tolerance, None)
            mm = min(Dm.values())
            if ZERO_DISTANCE < mm <= tolerance:
                return mid, CONTACT
            if mm <= ZERO_DISTANCE:
                hi = mid
            else:
                lo = mid


def close_fingers(
    hand: Hand,
    object_mesh: trimesh.Trimesh | None,
    pose: np.ndarray,
    joint_values: Mapping[str, float],
    scene: CollisionScene | None = None,
    *,
    tolerance: float = DEFAULT_CONTACT_TOLERANCE,
    overshoot: float | None = None,
) -> tuple[dict[str, float], dict[str, FingerClosing]]:
    """Close every finger of `hand` (base at `pose`, 4x4 in the object frame) onto the object.

    `joint_values`: the caller's (validated) settable joints; a closing joint named there starts
    from that value instead of its open value. `scene`: a `CollisionScene` of (hand, object),
    built from `object_mesh` when None. Returns (every movable joint's final value,
    {finger name: FingerClosing}).
    """
    tolerance = validate.tolerance(tolerance, "closing tolerance")
    if scene is None:
        if object_mesh is None:
            raise GraspInputError("close_fingers needs an object mesh or a collision scene")
        scene = build_scene(hand, object_mesh)
    pose = np.asarray(pose, dtype=float)
    # a full set of values (e.g. from full_joint_values) names mimic joints too: keep only the
    # values that are not their coupling, and never hold a joint that closing moves
    moved = {n for f in hand.fingers for n in hand.followers(f.closing_joint)}
    start = {
        n: v
        for n, v in _explicit(hand, full_joint_values(hand, joint_values)).items()
        if n not in moved and (n in joint_values or hand.joints[n].mimic is None)
    }
    for f in hand.fingers:
        start.setdefault(f.closing_joint, hand.open_value(f.closing_joint))
    values = full_joint_values(hand, start)
    info: dict[str, FingerClosing] = {}

    for f in hand.fingers:
        cj = hand.joints[f.closing_joint]
        moving = tuple(f.links)
        ov = (
            overshoot
            if overshoot is not None
            else min(10 * tolerance, 0.5 * _thinnest(hand, moving))
        )
        sw = _Sweep(hand, scene, pose, values, f.closing_joint, moving)
        t, D, status = _search(sw, hand.closed_limit(cj.name), tolerance, ov, f.direction)
        samples = sw.samples
        values = full_joint_values(hand, {**_explicit(hand, values), f.closing_joint: t})
        final_d = dict(D)
        broke = False
        coupled = hand.coupled_joint(f) if f.breakaway else None
        if coupled is not None and status in (CONTACT, BLOCKED):
            sub = set(hand.moved_links(coupled))
            touching = [ln for ln, d in D.items() if d <= tolerance]
            if touching and not any(ln in sub for ln in touching):
                # breakaway: the coupled joint closes alone from its coupled value, on in
                # the direction it moved with the closing joint
                cjc = hand.joints[coupled]
                sign2 = math.copysign(1.0, f.direction * _rates(hand, cj.name)[coupled])
                frozen = {**_explicit(hand, values), coupled: values[coupled]}
                values = full_joint_values(hand, frozen)
                sw2 = _Sweep(
                    hand, scene, pose, values, coupled, tuple(ln for ln in moving if ln in sub)
                )
                end2 = cjc.upper if sign2 > 0 else cjc.lower
                t2, D2, status2 = _search(sw2, end2, tolerance, ov, sign2)
                samples += sw2.samples
                values = full_joint_values(hand, {**frozen, coupled: t2})
                final_d.update(D2)
                broke = True
                status = CONTACT if status2 in (CONTACT, BLOCKED) else status2
        touching = tuple(ln for ln in moving if final_d.get(ln, math.inf) <= tolerance)
        info[f.name] = FingerClosing(
            f.name,
            status,
            f.closing_joint,
            values[f.closing_joint],
            touching,
            broke,
            coupled,
            final_d,
            samples,
        )
    return values, info


def _explicit(hand: Hand, values: Mapping[str, float]) -> dict[str, float]:
    """The values that `full_joint_values` cannot rederive: active joints and mimic joints whose
    value departs from their coupling (broken away)."""
    out = {}
    for n, v in values.items():
        j = hand.joints[n]
        if j.mimic is None or abs(follower_value(j, values[j.mimic[0]]) - v) > 1e-12:
            out[n] = v
    return out
