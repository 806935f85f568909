"""`make demo`'s own service client (tools/nodes.py ExampleClient), in a process of its own
against a running grasp_analyzer: the answer for the grasp-1 preset equals the in-process
engine's. (Catches the demo breaking on a change in the ROS layer it imports.)"""

import json
import os
import pathlib
import subprocess
import sys

import pytest

from grasp_quality.engine import Engine
from grasp_quality.experiments import paper

pytestmark = pytest.mark.ros

ROOT = pathlib.Path(__file__).resolve().parents[2]

SCRIPT = """
import json, sys
sys.path.insert(0, {tools!r})
import nodes
from grasp_quality.experiments import paper
ex = paper.load_examples()["grasp1"]
client = nodes.ExampleClient({service!r})
assert client.wait(30), "no service"
response, rtt = client.call(ex.hand, ex.object, ex.position, ex.quaternion, ex.joints)
print(json.dumps({{"success": response.success, "epsilon": response.epsilon,
                   "volume": response.volume, "message": response.message}}))
"""


def test_demo_client_gets_the_engines_answer(analyzer):
    script = SCRIPT.format(tools=str(ROOT / "tools"), service=analyzer.name_of("evaluate_grasp"))
    out = subprocess.run(
        [sys.executable, "-c", script],
        capture_output=True,
        text=True,
        timeout=120,
        env=os.environ.copy(),
        cwd=ROOT,
    )
    assert out.returncode == 0, out.stderr
    answer = json.loads(out.stdout.strip().splitlines()[-1])
    ex = paper.load_examples()["grasp1"]
    expected = Engine().evaluate(ex.hand, ex.object, ex.position, ex.quaternion, ex.joints)
    assert answer["success"], answer["message"]
    assert answer["epsilon"] == pytest.approx(expected.quality.epsilon, rel=1e-9)
    assert answer["volume"] == pytest.approx(expected.quality.volume, rel=1e-9)
