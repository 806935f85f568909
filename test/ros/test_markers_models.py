"""grasp_markers draws the closed hand's links and the object's mesh in the object frame
(TRIANGLE_LISTs), checked against a real evaluation: the object marker is the mesh's triangles,
every link with collision shapes has a marker, and every contact lies on the marker of its link."""

from __future__ import annotations

import numpy as np
import pytest
from visualization_msgs.msg import Marker

from grasp_quality.engine import Engine
from grasp_quality_node import markers

pytestmark = pytest.mark.ros


def test_links_and_object_are_drawn_where_the_contacts_are(barrett_grasp):
    engine = Engine()
    g = barrett_grasp
    ev = engine.evaluate(g["hand"], g["object"], g["position"], g["quaternion"], g["joints"])
    hand, obj = engine.load(g["hand"], g["object"])
    found = markers.evaluation_markers(ev, "object", hand=hand, obj=obj)
    assert len({(m.ns, m.id) for m in found}) == len(found)
    (drawn,) = [m for m in found if m.ns == markers.NS_OBJECT]
    assert drawn.type == Marker.TRIANGLE_LIST and drawn.header.frame_id == "object"
    points = np.array([(p.x, p.y, p.z) for p in drawn.points])
    assert len(points) == 3 * len(obj.mesh.faces)
    np.testing.assert_allclose(
        np.sort(np.unique(points.round(9), axis=0), axis=0),
        np.sort(np.unique(np.asarray(obj.mesh.vertices).round(9), axis=0), axis=0),
    )
    links = {m.id: m for m in found if m.ns == markers.NS_HAND}
    names = list(hand.links)
    with_shapes = {i for i, n in enumerate(names) if hand.links[n].shapes}
    assert set(links) == with_shapes and all(m.type == Marker.TRIANGLE_LIST for m in links.values())
    for patch in ev.patches:
        m = links[names.index(patch.link)]
        corners = np.array([(p.x, p.y, p.z) for p in m.points])
        lo, hi = corners.min(axis=0) - 1e-3, corners.max(axis=0) + 1e-3
        v = np.asarray(patch.vertices).reshape(-1, 3)
        assert np.all((v >= lo) & (v <= hi)), (patch.link, v, lo, hi)


def test_without_models_no_link_or_object_markers(barrett_grasp):
    engine = Engine()
    g = barrett_grasp
    ev = engine.evaluate(g["hand"], g["object"], g["position"], g["quaternion"], g["joints"])
    found = markers.evaluation_markers(ev, "object")
    assert not [m for m in found if m.ns in (markers.NS_HAND, markers.NS_OBJECT)]
