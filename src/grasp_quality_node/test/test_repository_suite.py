"""`colcon test --packages-select grasp_quality_node` runs the repository's test suite.

colcon's ament_python test step runs pytest on this package's test/ directory; the suite lives
in the repository's test/ (core and ROS tests, with their fixtures and pytest.ini), so this one
test runs it as `make test` does, in a child pytest, and fails with its output when it fails.
`make test` stays the README's command. GRASP_QUALITY_TEST_ARGS adds pytest arguments
(e.g. "-k replay" or "test/core"). Under colcon (which asks this pytest for a JUnit file in
the build directory) the child writes its own JUnit file next to it, repository_suite.xml, so
`colcon test-result` lists every test of the suite, not only this one.
"""

import os
import pathlib
import shlex
import subprocess
import sys

ROOT = pathlib.Path(__file__).resolve().parents[3]


def test_the_repository_suite_passes(request):
    suite = ROOT / "test"
    assert (ROOT / "pytest.ini").is_file() and suite.is_dir(), f"no test suite at {suite}"
    extra = shlex.split(os.environ.get("GRASP_QUALITY_TEST_ARGS", ""))
    args = extra if any(not a.startswith("-") for a in extra) else [*extra, str(suite)]
    xml = getattr(request.config.option, "xmlpath", None)  # colcon's --junit-xml
    if xml:
        args = [f"--junitxml={pathlib.Path(xml).resolve().parent / 'repository_suite.xml'}", *args]
    result = subprocess.run(
        [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", *args],
        cwd=ROOT,
        capture_output=True,
        text=True,
    )
    assert result.returncode == 0, result.stdout[-20000:] + result.stderr[-5000:]
