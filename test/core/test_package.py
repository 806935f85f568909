"""The core package's top level: its public names load on first use, so a client that needs
one light module (defaults, validate, the YAML reader) does not import trimesh, scipy and fcl."""

from __future__ import annotations

import importlib
import os
import pathlib
import subprocess
import sys

import pytest

import grasp_quality

SOURCE = pathlib.Path(__file__).resolve().parents[2] / "src" / "grasp_quality_node"
HEAVY = ("trimesh", "scipy", "fcl", "networkx")


def test_light_modules_do_not_import_the_heavy_ones():
    code = (
        "import sys\n"
        "import grasp_quality.defaults, grasp_quality.validate, grasp_quality.errors\n"
        "import grasp_quality.model.yaml_files, grasp_quality.status\n"
        f"print(','.join(m for m in {HEAVY!r} if m in sys.modules))\n"
    )
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(SOURCE)] + [env.get("PYTHONPATH", "")])
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=60
    )
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "", f"imported at once: {out.stdout.strip()}"


@pytest.mark.parametrize("name", grasp_quality.__all__)
def test_every_public_name_is_its_modules_object(name):
    module = importlib.import_module(grasp_quality._EXPORTS[name])
    assert getattr(grasp_quality, name) is getattr(module, name)
    assert name in dir(grasp_quality)


def test_from_import_and_unknown_names():
    from grasp_quality import GraspInputError, evaluate_wrenches, validate

    assert evaluate_wrenches.__module__ == "grasp_quality.wrench_space.quality"
    assert GraspInputError is importlib.import_module("grasp_quality.errors").GraspInputError
    assert validate.__name__ == "grasp_quality.validate"  # a submodule, not an export
    with pytest.raises(AttributeError, match="no attribute 'no_such_name'"):
        grasp_quality.no_such_name  # noqa: B018
