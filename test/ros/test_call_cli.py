"""The `evaluate_grasp` console script (the stand-in for `ros2 service call`) against a running
analyzer in another process: it prints the answer as YAML; bad request text is refused, naming
the fields."""

import subprocess

import pytest
import yaml

pytestmark = pytest.mark.ros

QUATERNION = "{x: 0.7071067811865476, y: 0.7071067811865476, z: 0.0, w: 0.0}"


@pytest.fixture(scope="module")
def run(installed):
    """Run the installed evaluate_grasp with arguments; returns the CompletedProcess."""
    exe = installed("evaluate_grasp")

    def run(*args, timeout=60):
        return subprocess.run([str(exe), *args], capture_output=True, text=True, timeout=timeout)

    return run


def test_cli_prints_the_answer_as_yaml(run, analyzer, barrett_grasp):
    z = barrett_grasp["position"][2]
    request = (
        f"{{hand: barrett, object: phone, hand_pose: {{position: {{z: {z}}}, "
        f"orientation: {QUATERNION}}}, joints: {{name: [spread], position: [0.0]}}}}"
    )
    done = run(request, "--service", analyzer.name_of("evaluate_grasp"), "--timeout", "20")
    assert done.returncode == 0, done.stdout + done.stderr
    answer = yaml.safe_load(done.stdout)
    assert answer["success"] is True and answer["force_closure"] is True
    assert answer["epsilon"] > 0 and answer["volume"] > 0
    q = answer["quality"]
    assert q["hand"] == "barrett" and q["object"] == "phone" and q["contacts"]
    assert q["contacts"][0]["link"] and len(q["contacts"][0]["cone_edges"]) > 0
    assert "requester: making request:" in done.stderr


def test_cli_brief_and_a_failed_answer(run, analyzer):
    done = run("{hand: no_such_hand}", "--service", analyzer.name_of("evaluate_grasp"), "--brief")
    assert done.returncode == 1, done.stdout + done.stderr
    answer = yaml.safe_load(done.stdout)
    assert set(answer) == {"success", "message", "epsilon", "volume", "force_closure"}
    assert answer["success"] is False and "no_such_hand" in answer["message"]


def test_cli_takes_the_ros2_service_call_arguments(run, analyzer):
    done = run(
        analyzer.name_of("evaluate_grasp"),
        "grasp_quality_msgs/srv/EvaluateGrasp",
        "{hand: no_such_hand}",
        "--brief",
    )
    assert done.returncode == 1 and "no_such_hand" in yaml.safe_load(done.stdout)["message"]
    done = run("/evaluate_grasp", "std_srvs/srv/Trigger", "{}")
    assert done.returncode == 2 and "EvaluateGrasp" in done.stderr


def test_cli_refuses_unknown_fields_naming_them(run):
    done = run("{hand: barrett, hand_pose: {positon: {x: 0.1}}, spred: 0.1}")
    assert done.returncode == 2
    assert "hand_pose.positon" in done.stderr and "spred" in done.stderr


@pytest.mark.parametrize(
    "text, words",
    [
        ("{cone_edges: -1}", ["cone_edges", "range"]),
        ("{as_given: 1}", ["as_given", "boolean"]),
        ("{hand_pose: {position: {x: abc}}}", ["hand_pose.position.x", "double"]),
        ("{joints: {name: spread}}", ["joints.name", "list"]),
        ("{hand: [", ["YAML"]),
    ],
)
def test_cli_refuses_values_of_the_wrong_type(run, text, words):
    done = run(text)
    assert done.returncode == 2
    for word in words:
        assert word in done.stderr, done.stderr


def test_cli_without_a_server_times_out(run):
    done = run("{}", "--service", "/nobody/evaluate_grasp", "--timeout", "0.5")
    assert done.returncode == 3 and "not available" in done.stderr
