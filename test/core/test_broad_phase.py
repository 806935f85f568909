"""The broad phase of fine meshes: `geometry.boxes.BoxIndex` against the brute-force box test,
and the collision scene's outer convex proxy (contact/collision.py) against fcl's exact
distance to the mesh."""

import numpy as np
import pytest
import trimesh

from grasp_quality.contact.closing import BOUND_STEP_DISTANCE, close_fingers
from grasp_quality.contact.collision import (
    PROXY_MIN_TRIANGLES,
    build_scene,
    link_distance,
    penetrating_links,
)
from grasp_quality.geometry.boxes import BoxIndex
from grasp_quality.model import registry
from grasp_quality.model.hand import link_poses


@pytest.mark.parametrize("seed", range(5))
def test_box_index_matches_brute_force(seed):
    rng = np.random.default_rng(seed)
    n = 6000
    lo = rng.uniform(-1, 1, (n, 3))
    size = rng.exponential(0.02, (n, 3))
    size[: n // 50] *= 40  # a few long boxes (a cylinder's side triangles)
    hi = lo + size
    index = BoxIndex(lo, hi)
    for _ in range(200):
        q_lo = rng.uniform(-1.2, 1.0, 3)
        q_hi = q_lo + rng.exponential(0.1, 3)
        brute = np.flatnonzero(np.all(lo <= q_hi, 1) & np.all(hi >= q_lo, 1))
        np.testing.assert_array_equal(index.overlapping(q_lo, q_hi), brute)


@pytest.mark.parametrize(
    "hand_id, mesh",
    [
        ("barrett", trimesh.creation.icosphere(subdivisions=5, radius=0.035)),
        # a cylinder's rim: where fcl's GJK against the bounding polytope overestimated
        ("dlr", trimesh.creation.cylinder(radius=0.03, height=0.06, sections=5000)),
        ("barrett", trimesh.creation.cylinder(radius=0.03, height=0.06, sections=5000)),
    ],
)
def test_half_space_bounds_are_lower_bounds_and_exact_near(hand_id, mesh):
    """A hand's links at many poses around a fine mesh, half of them close to its surface:
    with `far`, a distance above far is at most the exact one; at or below far it is the exact
    one; the pre-check's verdicts are the exact ones."""
    hand = registry.load_hand_by_id(hand_id)
    assert len(mesh.faces) >= PROXY_MIN_TRIANGLES
    scene = build_scene(hand, mesh)
    exact_scene = build_scene(hand, mesh)
    exact_scene.proxy = exact_scene.box = None  # the exact pre-check: fcl on every shape
    assert scene.proxy is not None
    rng = np.random.default_rng(1)
    far = 1e-4
    used = 0
    links = [n for n in hand.links if hand.links[n].shapes]
    verts = np.asarray(mesh.vertices)
    for i in range(300):
        link = str(rng.choice(links))
        T = np.eye(4)
        q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
        T[:3, :3] = q * np.sign(np.linalg.det(q))
        if i % 2:  # near the surface: a mesh vertex (the rim's among them) plus a little
            T[:3, 3] = verts[rng.integers(len(verts))] + rng.normal(size=3) * 0.01
        else:
            T[:3, 3] = rng.normal(size=3) * rng.uniform(0.0, 0.08)
        exact = link_distance(exact_scene, link, T)
        before = scene.proxy_queries
        bound = link_distance(scene, link, T, far)
        used += scene.proxy_queries > before
        if bound > far:
            assert bound <= exact + 1e-12, (link, bound, exact)
        else:
            assert bound == exact
        poses = {link: T}
        assert penetrating_links(scene, poses) == penetrating_links(exact_scene, poses)
    assert used > 10  # the bounds answered a good share of the far queries


@pytest.mark.parametrize("hand_id", ["barrett", "dlr"])
@pytest.mark.parametrize("fine", [False, True])
def test_batched_bounds_are_each_shapes_bound(hand_id, fine):
    """HalfSpaces.separations of all link shapes at once (the pre-check's) equals
    HalfSpaces.separation shape by shape (meshes and the DLR hand's spheres), against the
    handset's box and a fine sphere's 134 half-spaces, the hand at random poses."""
    from grasp_quality.contact import collision
    from grasp_quality.model.shapes import SPHERE

    hand = registry.load_hand_by_id(hand_id)
    mesh = (
        trimesh.creation.icosphere(subdivisions=5, radius=0.035)
        if fine
        else registry.load_object_by_id("phone").mesh
    )
    scene = build_scene(hand, mesh)
    spaces = scene.proxy if fine else scene.box
    assert spaces is not None and (scene.proxy is not None) == fine
    batch = scene.batch
    assert len(batch.links) == sum(len(v) for v in scene.links.values())
    rng = np.random.default_rng(3)
    for _ in range(50):
        base = np.eye(4)
        q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
        base[:3, :3] = q * np.sign(np.linalg.det(q))
        base[:3, 3] = rng.normal(size=3) * 0.06
        poses = {n: base @ T for n, T in link_poses(hand, {}).items()}
        frames = np.stack([poses[n] for n in batch.links]) @ batch.origins
        got = spaces.separations(batch, frames)
        want = []
        for name, entries in scene.links.items():
            for e in entries:
                T = poses[name] @ e.shape.origin
                if e.shape.kind == SPHERE:
                    want.append(spaces.separation(T[:3, 3][None], float(e.shape.radius)))
                else:
                    want.append(spaces.separation(e.points @ T[:3, :3].T + T[:3, 3]))
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-12)
        # the pre-check's own call: the same verdicts; a link left out is never apart
        left_out = str(rng.choice(batch.links))
        del poses[left_out]
        apart = collision._all_apart(scene, poses)
        expected = np.asarray(want) > 0.0
        expected[[n == left_out for n in batch.links]] = False
        np.testing.assert_array_equal(apart, expected)


@pytest.mark.parametrize("hand_id", ["barrett", "dlr"])
def test_the_pre_check_on_a_coarse_object_skips_only_shapes_apart_from_its_box(hand_id):
    """The handset (12 triangles: no half-space proxy) and a hand at poses around, inside and
    enclosing it: the pre-check that skips shapes outside the object's AABB gives the verdicts
    of fcl on every shape, and it skips some."""
    from grasp_quality.contact import collision

    hand = registry.load_hand_by_id(hand_id)
    mesh = registry.load_object_by_id("phone").mesh
    scene = build_scene(hand, mesh)
    exact_scene = build_scene(hand, mesh)
    exact_scene.proxy = exact_scene.box = None
    assert scene.proxy is None and scene.box is not None
    rng = np.random.default_rng(2)
    links = [n for n in hand.links if hand.links[n].shapes]
    size = float(np.max(mesh.extents))
    hits = skipped = 0
    for i in range(400):
        T = np.eye(4)
        q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
        T[:3, :3] = q * np.sign(np.linalg.det(q))
        T[:3, 3] = mesh.centroid + rng.normal(size=3) * size * (0.05 if i % 4 == 0 else 0.5)
        poses = {str(rng.choice(links)): T}
        got = penetrating_links(scene, poses)
        assert got == penetrating_links(exact_scene, poses), (poses, got)
        hits += bool(got)
        (link,) = poses
        first, n = scene.batch.first[link], len(scene.links[link])
        skipped += bool(collision._all_apart(scene, poses)[first : first + n].any())
    assert hits > 20 and skipped > 50, (hits, skipped)


@pytest.mark.parametrize("spread, z", [(1.047, -0.0678), (0.0, -0.062), (0.5, -0.07)])
def test_closing_with_the_bounds_stops_in_the_band_with_fewer_queries(spread, z):
    """With the half-space bounds far links step by their bound: another (conservative) step
    path, so a finger may stop elsewhere in the tolerance band, but with the same outcome, the
    same touching links at an exact distance in (0, tol], joints within the band's width of
    the closing without bounds, and far fewer exact queries."""
    from grasp_quality.defaults import DEFAULT_CONTACT_TOLERANCE as tol

    hand = registry.load_hand_by_id("barrett")
    mesh = trimesh.creation.icosphere(subdivisions=5, radius=0.035)
    pose = np.eye(4)
    pose[2, 3] = z
    with_proxy = build_scene(hand, mesh)
    without = build_scene(hand, mesh)
    without.proxy = None
    a, info_a = close_fingers(hand, mesh, pose, {"spread": spread}, with_proxy)
    b, info_b = close_fingers(hand, mesh, pose, {"spread": spread}, without)
    assert {k: v.status for k, v in info_a.items()} == {k: v.status for k, v in info_b.items()}
    assert {k: v.touching for k, v in info_a.items()} == {k: v.touching for k, v in info_b.items()}
    for finger, closing in info_a.items():
        for link in closing.touching:
            assert 0.0 < closing.distances[link] <= tol, (finger, link)
    # final distances: exact up to BOUND_STEP_DISTANCE, the (unqueried) bound beyond it
    poses = {n: pose @ T for n, T in link_poses(hand, a).items()}
    far = 0
    for closing in info_a.values():
        for link, d in closing.distances.items():
            exact = link_distance(without, link, poses[link])
            if d > BOUND_STEP_DISTANCE:
                assert exact >= d - 1e-12, (link, exact, d)
                far += 1
            else:
                assert d == pytest.approx(exact, abs=1e-12), link
    assert far > 0
    # a revolute joint through the band: at most tol over the link's lever (>= 10 mm here)
    assert all(abs(a[j] - b[j]) <= tol / 0.01 for j in a), {j: a[j] - b[j] for j in a}
    assert with_proxy.proxy_queries > 0
    assert with_proxy.queries < 0.7 * without.queries, (with_proxy.queries, without.queries)
