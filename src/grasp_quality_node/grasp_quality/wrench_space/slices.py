"""3-D slices of the 6-D grasp wrench space (the paper's "projections", section 3.4).

From the hull's halfspaces ``H x <= b`` fix three coordinates (the torque part for a force slice,
the force part for a torque slice), keep the remaining 3-D halfspaces, find an interior point as
the Chebyshev centre (``scipy.optimize.linprog``), intersect them with
``scipy.spatial.HalfspaceIntersection`` and triangulate the intersection's convex hull.

A slice is ``empty`` (with a reason) when there is no hull, the fixed values lie outside it, or the
slice has no 3-D interior (Chebyshev radius ``<= SLICE_MIN_RADIUS`` times the largest wrench norm:
it only touches the hull's boundary, or is flat).
"""

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike
from scipy.optimize import linprog
from scipy.spatial import ConvexHull, HalfspaceIntersection, QhullError

from grasp_quality.errors import GraspInputError
from grasp_quality.validate import as_finite_array
from grasp_quality.wrench_space.quality import QualityResult

#: Slices whose largest inscribed ball is smaller than this (times the largest wrench norm) are
#: empty.
SLICE_MIN_RADIUS = 1e-9
#: A halfspace whose free part has a norm below this is a constant constraint (kept or violated).
_FLAT_NORMAL = 1e-12
_FREE = {"force": slice(0, 3), "torque": slice(3, 6)}
_OTHER = {"force": "torque", "torque": "force"}


@dataclass(frozen=True, eq=False)
class Slice:
    """One 3-D slice of the wrench space.

    name : str, 'force_at_zero_torque' | 'torque_at_zero_force' | 'force_at_worst_torque'
      | 'torque_at_worst_force' (standard slices), or a caller's name.
    space : str, 'force' | 'torque', the three free coordinates.
    fixed : (3,) float, values of the three fixed coordinates (the other part of the wrench).
    vertices : (V, 3) float, slice hull vertices in wrench units; (0, 3) when empty.
    triangles : (T, 3) int, indices into vertices, counter-clockwise seen from outside; (0, 3)
      when empty.
    empty : bool, True when the slice has no 3-D interior.
    reason : str, '' unless empty.
    """

    name: str
    space: str
    fixed: np.ndarray
    vertices: np.ndarray
    triangles: np.ndarray
    empty: bool
    reason: str


def slice_hull(
    result: QualityResult, space: str, fixed: ArrayLike, *, name: str | None = None
) -> Slice:
    """Slice ``result``'s hull with three coordinates fixed.

    Parameters
    ----------
    result : QualityResult
      Its exact hull's halfspaces (``result.hull_equations()``, (F, 7)) are cut.
    space : str
      'force' (free force coordinates, torque fixed) or 'torque' (free torque, force fixed).
    fixed : (3,) float
      Values of the fixed coordinates.
    name : str or None
      Slice name; None gives '<space>_at_fixed_<other>'.

    Returns
    -------
    slice : Slice
    """
    if space not in _FREE:
        raise GraspInputError(f"space: expected 'force' or 'torque', got {space!r}")
    fixed = as_finite_array("fixed", fixed, (3,)).copy()
    fixed.flags.writeable = False
    name = name or f"{space}_at_fixed_{_OTHER[space]}"
    eq = result.hull_equations()
    if eq is None:
        return _empty(name, space, fixed, f"no hull ({result.reason})")
    a = eq[:, _FREE[space]]
    b = eq[:, 6] + eq[:, _FREE[_OTHER[space]]] @ fixed
    scale = float(np.max(np.linalg.norm(result.wrenches, axis=1)))
    constant = np.linalg.norm(a, axis=1) < _FLAT_NORMAL
    if np.any(b[constant] > SLICE_MIN_RADIUS * scale):
        return _empty(
            name, space, fixed, f"fixed {_OTHER[space]} {fixed.tolist()} lies outside the hull"
        )
    halfspaces = np.unique(np.column_stack([a, b])[~constant], axis=0)
    return _intersect(name, space, fixed, halfspaces, scale)


def standard_slices(result: QualityResult) -> tuple[Slice, ...]:
    """The paper's four slices of ``result``: a tuple of four :class:`Slice`.

    force_at_zero_torque, torque_at_zero_force, force_at_worst_torque (torque fixed at
    ``result.worst_torque``) and torque_at_worst_force (force fixed at ``result.worst_force``);
    the last two are empty when ``result.worst_wrench`` is None.
    """
    zero = np.zeros(3)
    out = [
        slice_hull(result, "force", zero, name="force_at_zero_torque"),
        slice_hull(result, "torque", zero, name="torque_at_zero_force"),
    ]
    for space, name, part in (
        ("force", "force_at_worst_torque", result.worst_torque),
        ("torque", "torque_at_worst_force", result.worst_force),
    ):
        if part is None:
            out.append(_empty(name, space, np.zeros(3), f"no worst-case wrench ({result.reason})"))
        else:
            out.append(slice_hull(result, space, part, name=name))
    return tuple(out)


def _intersect(name, space, fixed, halfspaces, scale):
    a, b = halfspaces[:, :3], halfspaces[:, 3]
    norm = np.linalg.norm(a, axis=1)
    lp = linprog(
        c=[0, 0, 0, -1],
        A_ub=np.column_stack([a, norm]),
        b_ub=-b,
        bounds=[(None, None)] * 3 + [(0, None)],
        method="highs",
    )
    if lp.status == 2:
        return _empty(
            name, space, fixed, f"fixed {_OTHER[space]} {fixed.tolist()} lies outside the hull"
        )
    if lp.status != 0:
        return _empty(name, space, fixed, f"interior point LP failed: {lp.message}")
    centre, radius = lp.x[:3], lp.x[3]
    if radius <= SLICE_MIN_RADIUS * scale:
        return _empty(
            name,
            space,
            fixed,
            f"slice has no interior (inscribed radius {radius:.3g}): "
            "it only touches the hull's boundary",
        )
    try:
        points = HalfspaceIntersection(halfspaces, centre).intersections
        hull = ConvexHull(points)
    except (QhullError, ValueError) as exc:
        return _empty(
            name, space, fixed, f"slice is flat (Qhull: {str(exc).strip().splitlines()[0]})"
        )
    index = np.full(len(points), -1)
    index[hull.vertices] = np.arange(len(hull.vertices))
    tri = hull.simplices.copy()
    p = points[tri]
    outward = np.einsum(
        "ij,ij->i", np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]), hull.equations[:, :3]
    )
    tri[outward < 0] = tri[outward < 0][:, ::-1]
    return _make(name, space, fixed, points[hull.vertices], index[tri], False, "")


def _empty(name, space, fixed, reason):
    return _make(name, space, fixed, np.zeros((0, 3)), np.zeros((0, 3), dtype=int), True, reason)


def _make(name, space, fixed, vertices, triangles, empty, reason):
    for array in (fixed, vertices, triangles):
        array.flags.writeable = False
    return Slice(name, space, fixed, vertices, triangles, empty, reason)
