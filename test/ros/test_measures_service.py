"""Measures beyond the paper through evaluate_grasp (issue 13): the installed grasp_analyzer in
its own process answers the measures asked for, in order, with the soft contact model too; a bad
measure request gets success false naming the field, and the server keeps serving."""

import pytest
from geometry_msgs.msg import Wrench

from grasp_quality_msgs.srv import EvaluateGrasp

pytestmark = pytest.mark.ros


@pytest.fixture(scope="module")
def client(ros, analyzer):
    return ros.wait_for_service(EvaluateGrasp, analyzer.name_of("evaluate_grasp"), proc=analyzer)


def test_default_measures_are_the_papers_two(ros, client, make_request):
    r = ros.call(client, make_request())
    assert r.success, r.message
    assert [m.name for m in r.measures] == ["epsilon_l1", "volume_l1"]
    assert [m.value for m in r.measures] == [r.epsilon, r.volume]
    assert list(r.quality.measures) == list(r.measures) and r.quality.contact_model == "hard"


def test_requested_measures_come_back_in_order(ros, client, make_request):
    req = make_request()
    req.measures = ["isotropy", "gravity_resistance", "task_scale", "epsilon_l1"]
    req.gravity_direction.z = -1.0
    req.task_wrenches = [Wrench()]
    req.task_wrenches[0].force.z = 1.0
    r = ros.call(client, req)
    assert r.success, r.message
    got = {m.name: m for m in r.measures}
    assert [m.name for m in r.measures] == list(req.measures)
    assert got["epsilon_l1"].value == r.epsilon
    assert 0 < got["isotropy"].value <= 1 and got["gravity_resistance"].value > 0
    # a pure +z force at zero torque is the same ray: task_scale of it is gravity_resistance
    assert got["task_scale"].value == pytest.approx(got["gravity_resistance"].value)
    assert got["gravity_resistance"].unit


def test_soft_contacts_are_reported_and_hold_at_least_as_much(ros, client, make_request):
    hard = ros.call(client, make_request())
    req = make_request()
    req.contact_model = "soft"
    soft = ros.call(client, req)
    assert soft.success and soft.quality.contact_model == "soft"
    assert soft.epsilon >= hard.epsilon - 1e-12 and soft.volume >= hard.volume


@pytest.mark.parametrize(
    "setup,field",
    [
        (lambda r: setattr(r, "measures", ["epsilon_l7"]), "measures[0]"),
        (lambda r: setattr(r, "measures", ["gravity_resistance"]), "gravity_direction"),
        (lambda r: setattr(r, "measures", ["task_scale"]), "task_wrenches"),
        (
            lambda r: (
                setattr(r, "measures", ["robust_epsilon_mean"]),
                setattr(r, "samples", 10**6),
            ),
            "samples",
        ),
        (lambda r: setattr(r, "contact_model", "squishy"), "contact_model"),
    ],
)
def test_bad_measure_requests_name_the_field(ros, client, make_request, setup, field):
    req = make_request()
    setup(req)
    r = ros.call(client, req)
    assert not r.success and field in r.message
    assert ros.call(client, make_request()).success  # still serving


def test_topic_path_publishes_the_measure_parameters(ros, launch_node, barrett_grasp):
    """An analyzer with measures, a soft contact model and gravity as parameters: its
    grasp_quality carries them, and its markers list them."""
    from grasp_quality_node.markers import NS_MEASURES
    from test.ros.test_analyzer import Stream

    proc = launch_node(
        "grasp_analyzer",
        namespace="/measures_topic",
        params_file="config/analyzer.yaml",
        params={
            "measures": ["epsilon_l1", "gravity_resistance", "isotropy"],
            "contact_model": "soft",
            "gravity_direction": [0.0, 0.0, -1.0],
        },
    )
    stream = Stream(ros, proc, barrett_grasp)
    stream.send(barrett_grasp)
    stream.wait()
    q = stream.quality[-1]
    assert q.contact_model == "soft"
    assert [m.name for m in q.measures] == ["epsilon_l1", "gravity_resistance", "isotropy"]
    assert q.measures[0].value == q.epsilon and q.measures[1].value > 0
    text = [m for m in stream.markers[-1].markers if m.ns == NS_MEASURES]
    assert text and "gravity_resistance" in text[0].text


def test_measure_parameters_change_at_runtime_and_bad_values_are_refused(
    ros, launch_node, barrett_grasp
):
    """The measure parameters change one at a time, in any order: each must be a usable value
    (refused with the reason otherwise, at most MAX_MESSAGE_LENGTH characters, and the node
    keeps its values); while they do not fit together (gravity_resistance before its
    direction) each input is refused with one warning naming them. gravity_direction comes as
    a double array (as `ros2 param set` sends it)."""
    from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
    from rcl_interfaces.srv import SetParameters

    from grasp_quality.defaults import MAX_MESSAGE_LENGTH
    from test.ros.test_analyzer import Stream

    proc = launch_node(
        "grasp_analyzer",
        namespace="/measures_runtime",
        params_file="config/analyzer.yaml",
        params={"measures": ["epsilon_l1"]},
    )
    stream = Stream(ros, proc, barrett_grasp)
    setter = ros.wait_for_service(
        SetParameters, proc.name_of("grasp_analyzer/set_parameters"), proc=proc
    )

    def set_param(name, value):
        if isinstance(value, str):
            v = ParameterValue(type=ParameterType.PARAMETER_STRING, string_value=value)
        elif isinstance(value[0], str):
            v = ParameterValue(type=ParameterType.PARAMETER_STRING_ARRAY, string_array_value=value)
        else:
            v = ParameterValue(type=ParameterType.PARAMETER_DOUBLE_ARRAY, double_array_value=value)
        request = SetParameters.Request(parameters=[Parameter(name=name, value=v)])
        return ros.call(setter, request).results[0]

    with_gravity = ["epsilon_l1", "gravity_resistance"]
    assert set_param("measures", with_gravity).successful  # a usable value on its own
    stream.send(barrett_grasp)  # but no direction yet: the input is refused, naming it
    assert ros.spin_until(lambda: "needs a non-zero direction" in proc.output(), 10)
    assert set_param("gravity_direction", [0.0, 0.0, -1.0]).successful
    stream.send(barrett_grasp)
    assert ros.spin_until(lambda: stream.quality and len(stream.quality[-1].measures) == 2, 10)
    q = stream.quality[-1]
    assert [m.name for m in q.measures] == with_gravity and q.measures[1].value > 0
    for name, value, words in (
        ("gravity_direction", [0.0, 0.0], "gravity_direction"),
        ("gravity_direction", [0.0, float("nan"), -1.0], "gravity_direction"),
        ("gravity_direction", "x" * 5000, "gravity_direction"),
        ("contact_model", "squishy", "contact_model"),
        ("measures", ["epsilon_l1", "no_such_measure"], "no_such_measure"),
    ):
        result = set_param(name, value)
        assert not result.successful and words in result.reason, (name, value, result.reason)
        assert len(result.reason) <= MAX_MESSAGE_LENGTH
    before = len(stream.quality)
    stream.send(barrett_grasp)  # a new stamp: evaluated again, with the settings it had
    stream.wait(before + 1)
    assert [m.name for m in stream.quality[-1].measures] == with_gravity
    assert stream.quality[-1].measures[1].value > 0
    assert "internal error" not in proc.output() and "Traceback" not in proc.output()


def test_measure_parameters_that_do_not_fit_together_stop_the_start(launch_node):
    proc = launch_node(
        "grasp_analyzer",
        namespace="/measures_start",
        params={"measures": ["gravity_resistance"]},
    )
    assert proc.wait(20) == 1
    out = proc.output()
    assert "gravity_direction" in out and "needs a non-zero direction" in out, out
    assert "Traceback" not in out


def test_search_records_carry_the_measures(analyzer, launch_node, tmp_path):
    from test.ros.test_search import SEARCH_YAML, read_bag

    bag = tmp_path / "measured"
    proc = launch_node(
        "grasp_search",
        params_file=SEARCH_YAML,
        params={
            "services": [analyzer.name_of("evaluate_grasp")],
            "bag_path": str(bag),
            "grid.minimum": [0.0, 0.0],
            "grid.maximum": [0.015, 0.0],
            "grid.step": [0.015, 0.015],
            "measures": ["epsilon_l1", "min_singular_value"],
        },
    )
    assert proc.wait(60) == 0, proc.log_path.read_text(errors="replace")
    records = read_bag(bag)["/search_records"]
    evaluated = [r for r in records if r.status == "evaluated"]
    assert evaluated
    for r in evaluated:
        assert list(r.request.measures) == ["epsilon_l1", "min_singular_value"]
        assert [m.name for m in r.quality.measures] == list(r.request.measures)
        assert r.quality.measures[0].value == r.quality.epsilon
