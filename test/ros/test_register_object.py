"""register_object on a real grasp_analyzer: a mesh or a primitive sent at runtime is checked
like an object file, then evaluate_grasp, the topic path's `object` parameter and a search use
it like an installed object; installed ids and bad meshes are refused with the reason."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh
from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
from rcl_interfaces.srv import SetParameters
from shape_msgs.msg import Mesh as MeshMsg
from shape_msgs.msg import MeshTriangle, SolidPrimitive

from grasp_quality.defaults import MAX_REGISTERED_OBJECTS
from grasp_quality_msgs.msg import GraspQuality
from grasp_quality_msgs.srv import EvaluateGrasp, RegisterObject
from grasp_quality_node import convert

pytestmark = pytest.mark.ros

#: the paper's palm-on-the-side pose (config/search.yaml's base pose)
SIDE = {"position": (0.02805, 0.0, 0.0), "quaternion": (0.5, -0.5, -0.5, 0.5), "joints": {}}


@pytest.fixture(scope="module")
def reg(module_launcher, ros):
    proc = module_launcher("grasp_analyzer", namespace="/reg")
    register = ros.wait_for_service(RegisterObject, proc.name_of("register_object"), proc=proc)
    evaluate = ros.wait_for_service(EvaluateGrasp, proc.name_of("evaluate_grasp"), proc=proc)
    return proc, register, evaluate


def mesh_msg(mesh):
    msg = MeshMsg()
    msg.vertices = [convert.point_msg(v) for v in np.asarray(mesh.vertices)]
    msg.triangles = [MeshTriangle(vertex_indices=[int(i) for i in f]) for f in mesh.faces]
    return msg


def request(oid, mesh=None, primitive=None, material="plastic", mass=0.2):
    req = RegisterObject.Request(id=oid, material=material, mass=mass)
    if mesh is not None:
        req.mesh = mesh_msg(mesh)
    if primitive is not None:
        req.primitive = primitive
    return req


def test_a_registered_mesh_is_evaluated_like_an_installed_object(ros, reg, make_request):
    proc, register, evaluate = reg
    box = trimesh.creation.box(extents=(0.056, 0.1, 0.03))
    answer = ros.call(register, request("seen_box", box))
    assert answer.success, answer.message
    assert "seen_box" in answer.message and "12 triangles" in answer.message
    r = ros.call(evaluate, make_request(object="seen_box", **SIDE))
    assert r.success, r.message
    assert r.quality.object == "seen_box" and r.quality.contacts
    assert r.quality.status_code == GraspQuality.OK
    # the torque scale r is the registered mesh's (centroid to farthest corner)
    assert r.quality.max_radius == pytest.approx(np.linalg.norm([0.028, 0.05, 0.015]))


def test_a_primitive_is_registered(ros, reg, make_request):
    _, register, evaluate = reg
    sphere = SolidPrimitive(type=SolidPrimitive.SPHERE, dimensions=[0.03])
    answer = ros.call(register, request("seen_ball", primitive=sphere))
    assert answer.success, answer.message
    r = ros.call(evaluate, make_request(object="seen_ball", position=(0.0, 0.0, 0.1)))
    assert r.quality.object == "seen_ball" and "unknown object" not in r.message


def test_the_topic_path_takes_a_registered_object(ros, reg):
    proc, register, _ = reg
    cyl = SolidPrimitive(type=SolidPrimitive.CYLINDER, dimensions=[0.1, 0.02])
    assert ros.call(register, request("seen_can", primitive=cyl)).success
    client = ros.wait_for_service(SetParameters, proc.name_of("grasp_analyzer/set_parameters"))
    value = ParameterValue(type=ParameterType.PARAMETER_STRING, string_value="seen_can")
    result = ros.call(
        client, SetParameters.Request(parameters=[Parameter(name="object", value=value)])
    )
    assert result.results[0].successful, result.results[0].reason


def _points_only():
    req = request("points", trimesh.creation.box(extents=(0.05,) * 3))
    req.mesh.triangles = []
    return req


def open_box():
    box = trimesh.creation.box(extents=(0.05, 0.05, 0.05))
    return trimesh.Trimesh(box.vertices, box.faces[:-1], process=False)


@pytest.mark.parametrize(
    "make, words",
    [
        (
            lambda: request("phone", trimesh.creation.box(extents=(0.05,) * 3)),
            ["phone", "installed"],
        ),
        (lambda: request("holey", open_box()), ["watertight"]),
        (
            lambda: request(
                "nan_box",
                trimesh.Trimesh([[np.nan, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 1, 2]], process=False),
            ),
            ["NaN"],
        ),
        (lambda: request("huge", trimesh.creation.box(extents=(50.0,) * 3)), ["across"]),
        (lambda: request("no_mass", trimesh.creation.box(extents=(0.05,) * 3), mass=0.0), ["mass"]),
        (
            lambda: request(
                "wood", trimesh.creation.box(extents=(0.05,) * 3), material="unobtainium"
            ),
            ["material"],
        ),
        (lambda: request("../x", trimesh.creation.box(extents=(0.05,) * 3)), ["id"]),
        (lambda: request("nothing"), ["no triangles", "primitive"]),
        (lambda: _points_only(), ["8 vertices but no triangles"]),
        (  # 5 cm of wood given in grams: denser than any material
            lambda: request("grams", trimesh.creation.box(extents=(0.05,) * 3), mass=60.0),
            ["density", "denser than any material", "kilograms"],
        ),
        (
            lambda: request(
                "cone", primitive=SolidPrimitive(type=SolidPrimitive.CONE, dimensions=[0.1, 0.02])
            ),
            ["primitive"],
        ),
    ],
)
def test_bad_registrations_are_refused_naming_the_problem(ros, reg, make, words, make_request):
    proc, register, evaluate = reg
    answer = ros.call(register, make())
    assert not answer.success
    for word in words:
        assert word in answer.message, answer.message
    assert proc.alive and "Traceback" not in proc.output()
    assert ros.call(evaluate, make_request()).success  # the phone is still the phone


def test_the_oldest_registration_is_dropped(ros, reg, make_request):
    _, register, evaluate = reg
    box = trimesh.creation.box(extents=(0.04, 0.04, 0.04))
    for i in range(MAX_REGISTERED_OBJECTS + 1):
        answer = ros.call(register, request(f"many_{i}", box))
        assert answer.success, answer.message
    assert "dropped the oldest" in answer.message
    gone = ros.call(evaluate, make_request(object="many_0"))
    assert not gone.success and "unknown object" in gone.message
    kept = ros.call(evaluate, make_request(object=f"many_{MAX_REGISTERED_OBJECTS}", **SIDE))
    assert "unknown object" not in kept.message


def test_the_same_request_again_is_answered_from_the_object_held(ros, reg, make_request):
    """A resend (call_service after 5 s) or a periodic update of an unchanged object is not
    checked and registered again: the answer says so, and the object becomes the newest, so
    the next registrations drop the others first. A changed request registers anew."""
    _, register, evaluate = reg
    sphere = trimesh.creation.icosphere(subdivisions=4, radius=0.03)
    first = ros.call(register, request("again", sphere))
    assert first.success and "unchanged" not in first.message, first.message
    same = ros.call(register, request("again", sphere))
    assert same.success and "unchanged: the same request again" in same.message, same.message
    assert same.message.startswith("registered object 'again': 5120 triangles")
    box = trimesh.creation.box(extents=(0.04, 0.04, 0.04))
    for i in range(MAX_REGISTERED_OBJECTS - 1):
        assert ros.call(register, request(f"other_{i}", box)).success
    assert "unchanged" in ros.call(register, request("again", sphere)).message  # the newest
    answer = ros.call(register, request("one_more", box))
    assert "dropped the oldest: other_0" in answer.message, answer.message
    r = ros.call(evaluate, make_request(object="again", position=(0.0, 0.0, 0.1)))
    assert "unknown object" not in r.message, r.message
    heavier = ros.call(register, request("again", sphere, mass=0.3))
    assert heavier.success and "unchanged" not in heavier.message, heavier.message
    assert "0.3 kg" in heavier.message


def test_a_search_uses_a_registered_object(ros, reg, launch_node, tmp_path):
    import collections
    import pathlib

    from rosbags.highlevel import AnyReader

    from grasp_quality_node import bags

    proc, register, _ = reg
    box = trimesh.creation.box(extents=(0.056, 0.2, 0.03))
    assert ros.call(register, request("seen_slab", box)).success
    bag = tmp_path / "slab"
    search = launch_node(
        "grasp_search",
        params_file=pathlib.Path(__file__).resolve().parents[2] / "config" / "search.yaml",
        params={
            "object": "seen_slab",
            "services": [proc.name_of("evaluate_grasp")],
            "bag_path": str(bag),
            "grid.minimum": [-0.015, -0.015],
            "grid.maximum": [0.015, 0.015],
        },
    )
    assert search.wait(90) == 0, search.log_path.read_text()
    out = search.log_path.read_text()
    assert "not installed here" in out  # the servers pre-check it
    got = collections.defaultdict(list)
    with AnyReader([bag], default_typestore=bags.typestore()) as reader:
        for c, _t, raw in reader.messages():
            got[c.topic].append(reader.deserialize(raw, c.msgtype))
    records = got["/search_records"]
    assert sorted(r.index for r in records) == list(range(9))
    assert all(r.server == proc.name_of("evaluate_grasp") for r in records)
    evaluated = [r for r in records if r.status == "evaluated"]
    assert evaluated and all(r.quality.object == "seen_slab" for r in evaluated)
