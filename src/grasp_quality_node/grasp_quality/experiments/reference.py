"""Reference values to hold the engine against: the same grasp on the exact surface that a
tessellated object approximates.

`sphere_epsilon(evaluation, centre, radius)`: the evaluation's contact links, at its final
joints, touching the exact sphere instead of the mesh. Each link's contact is its nearest point
of the sphere (fcl, exact for a sphere), the normal radial, the friction and pyramid sides of
the evaluation; the torque origin and scale of the evaluated object. A tessellated sphere's
evaluation should approach it as the mesh gets finer (README, Contact regions).
"""

from __future__ import annotations

import fcl
import numpy as np

from grasp_quality.contact.collision import build_scene
from grasp_quality.engine import GraspEvaluation
from grasp_quality.model import registry
from grasp_quality.wrench_space.quality import evaluate_contacts


def sphere_epsilon(evaluation: GraspEvaluation, centre: np.ndarray, radius: float) -> float | None:
    """Epsilon of `evaluation`'s grasp on the exact sphere (centre (3,) m, radius m) in the
    object frame; None when a contact link reaches inside the sphere (a coarse mesh, inscribed
    in it, lets the fingers close further) or the evaluation has no contacts."""
    if not evaluation.patches or evaluation.quality is None:
        return None
    sphere = fcl.CollisionObject(fcl.Sphere(float(radius)), fcl.Transform(np.asarray(centre)))
    obj = registry.load_object_by_id(evaluation.object)
    scene = build_scene(registry.load_hand_by_id(evaluation.hand), obj.mesh)  # the link shapes
    points = []
    for link in sorted({p.link for p in evaluation.patches}):
        best = None
        for e in scene.links[link]:
            T = evaluation.link_poses[link] @ e.shape.origin
            e.obj.setRotation(T[:3, :3])
            e.obj.setTranslation(T[:3, 3])
            result = fcl.DistanceResult()
            request = fcl.DistanceRequest(enable_nearest_points=True)
            d = fcl.distance(e.obj, sphere, request, result)
            if d <= 0.0:
                return None
            if best is None or d < best[0]:
                best = (d, np.asarray(result.nearest_points[1], dtype=float))
        points.append(best[1])
    points = np.array(points)
    normals = (np.asarray(centre) - points) / np.linalg.norm(centre - points, axis=1)[:, None]
    return evaluate_contacts(
        points,
        normals,
        evaluation.patches[0].mu,
        torque_origin=obj.center_of_mass,
        max_radius=obj.max_radius,
        cone_edges=evaluation.cone_edges,
    ).epsilon


__all__ = ["sphere_epsilon"]
