"""The launch files, checked without `launch` (not installable here; real ROS 2 installs run them).

Every launch file of grasp_quality_node (source launch/ and the installed share/launch/) is
parsed; its substitutions are resolved with the arguments' defaults; every package it names must
be installed, every executable must be where `ros2 run` / launch_ros look
(<prefix>/lib/<package>/<exec>), every params file and included file must exist, the params file
must hold parameters for the launched node's name, and, when the node's module declares its
parameters in a PARAMETERS dict (grasp_quality_node.analyzer does), every parameter in the file
must be one it declares (rclpy would silently ignore a misspelt one). Tags and attributes are
checked against the XML frontend's, so a ROS 1 style `type=` or a typo fails here, not on a
robot. Python launch files are not supported by this test: write XML (or YAML).
"""

import configparser
import importlib
import os
import pathlib
import re
import xml.etree.ElementTree as ET

import pytest
import yaml

from grasp_quality.installed import prefixes

pytestmark = pytest.mark.ros

ROOT = pathlib.Path(__file__).resolve().parents[2]
PACKAGE = "grasp_quality_node"
SOURCE_LAUNCH = ROOT / "src" / PACKAGE / "launch"
REQUIRED = ["analyzer.launch.xml"]

_COMMON = {"if", "unless"}
#: tag -> attributes of the launch / launch_ros XML frontend (Jazzy)
TAGS = {
    "launch": {"version"},
    "arg": {"name", "default", "description"},
    "choice": {"value"},
    "let": {"name", "value"},
    "node": {
        "pkg",
        "exec",
        "name",
        "namespace",
        "output",
        "args",
        "ros_args",
        "respawn",
        "respawn_delay",
        "launch-prefix",
        "exec_name",
        "emulate_tty",
        "sigterm_timeout",
        "sigkill_timeout",
        "cwd",
        "on_exit",
    },
    "param": {"name", "value", "from", "sep", "type", "allow_substs"},
    "remap": {"from", "to"},
    "env": {"name", "value"},
    "include": {"file"},
    "group": {"scoped", "forwarding"},
    "push-ros-namespace": {"namespace"},
    "push_ros_namespace": {"namespace"},
    "set_env": {"name", "value"},
    "set-env": {"name", "value"},
    "unset_env": {"name"},
    "unset-env": {"name"},
    "set_parameter": {"name", "value"},
    "set-parameter": {"name", "value"},
    "set_remap": {"from", "to"},
    "set-remap": {"from", "to"},
    "executable": {
        "cmd",
        "cwd",
        "name",
        "args",
        "shell",
        "output",
        "launch-prefix",
        "emulate_tty",
        "sigterm_timeout",
        "sigkill_timeout",
        "respawn",
        "respawn_delay",
    },
    "log": {"message"},
    "timer": {"period"},
}
_SUBST = re.compile(r"\$\(([^$()]*)\)")


def package_share(pkg):
    for prefix in prefixes():
        if (prefix / "share" / pkg / "package.xml").is_file():
            return prefix / "share" / pkg
    return None


def package_prefix(pkg):
    share = package_share(pkg)
    return None if share is None else share.parent.parent


def launch_files():
    share = package_share(PACKAGE)
    installed = sorted((share / "launch").glob("*")) if share else []
    return sorted(SOURCE_LAUNCH.glob("*")), [p for p in installed if p.is_file()]


class LaunchChecker:
    def __init__(self, path):
        self.path = path
        self.vars = {}
        self.errors = []
        self.nodes = []  # (pkg, exec, name, namespace, [params files])

    def fail(self, text):
        self.errors.append(f"{self.path.name}: {text}")

    def resolve(self, text):
        if text is None:
            return None
        for _ in range(20):  # innermost substitutions first
            m = _SUBST.search(text)
            if not m:
                return text
            text = text[: m.start()] + self._substitute(m.group(1).split()) + text[m.end() :]
        self.fail(f"substitutions nest too deeply in {text!r}")
        return text

    def _substitute(self, words):
        kind, rest = words[0], words[1:]
        if kind in ("find-pkg-share", "find-pkg-prefix"):
            where = (package_share if kind == "find-pkg-share" else package_prefix)(rest[0])
            if where is None:
                self.fail(f"$({kind} {rest[0]}): package not installed")
                return f"/missing/{rest[0]}"
            return str(where)
        if kind == "var":
            if rest[0] not in self.vars:
                self.fail(f"$(var {rest[0]}): no such arg or let")
                return ""
            return self.vars[rest[0]]
        if kind == "env" or kind == "optenv":
            return os.environ.get(rest[0], " ".join(rest[1:]))
        if kind == "dirname":
            return str(self.path.parent)
        if kind == "filename":
            return str(self.path)
        self.fail(f"substitution $({' '.join(words)}) is not checked by this test")
        return ""

    def check_tree(self, element):
        if element.tag not in TAGS:
            self.fail(f"unknown tag <{element.tag}>")
        else:
            unknown = set(element.attrib) - TAGS[element.tag] - _COMMON
            if unknown:
                self.fail(f"<{element.tag}>: unknown attribute(s) {', '.join(sorted(unknown))}")
        handler = getattr(self, "_tag_" + element.tag.replace("-", "_"), None)
        if handler:
            handler(element)
        elif element.tag not in ("node", "include", "executable"):
            for child in element:
                self.check_tree(child)

    def _tag_arg(self, e):
        if "name" not in e.attrib:
            self.fail("<arg> without a name")
            return
        self.vars[e.get("name")] = self.resolve(e.get("default", ""))

    def _tag_let(self, e):
        self.vars[e.get("name")] = self.resolve(e.get("value", ""))

    def _tag_node(self, e):
        pkg, exe = self.resolve(e.get("pkg")), self.resolve(e.get("exec"))
        if not pkg or not exe:
            self.fail("<node> needs pkg and exec")
            return
        prefix = package_prefix(pkg)
        if prefix is None:
            self.fail(f"<node pkg='{pkg}'>: package not installed")
        else:
            path = prefix / "lib" / pkg / exe
            if not (path.is_file() and os.access(path, os.X_OK)):
                self.fail(f"<node exec='{exe}'>: no executable {path}")
        params = []
        for child in e:
            if child.tag not in ("param", "remap", "env"):
                self.fail(f"<node> child <{child.tag}> not allowed")
                continue
            unknown = set(child.attrib) - TAGS.get(child.tag, set()) - _COMMON
            if unknown:
                self.fail(f"<{child.tag}>: unknown attribute(s) {', '.join(sorted(unknown))}")
            if child.tag == "param" and child.get("value") is not None:
                self._check_param_value(child.get("name"), self.resolve(child.get("value")))
            if child.tag == "param" and child.get("from") is not None:
                path = pathlib.Path(self.resolve(child.get("from")))
                if not path.is_file():
                    self.fail(f"<param from='{child.get('from')}'>: no file {path}")
                else:
                    params.append(path)
        self.nodes.append(
            (
                pkg,
                exe,
                self.resolve(e.get("name")) or exe,
                self.resolve(e.get("namespace")) or "",
                params,
            )
        )

    def _check_param_value(self, name, text):
        """launch_ros (evaluate_parameters) reads a <param value> as YAML and accepts only a
        bool, int, float or string, or a non-empty list of one of them: an empty value is
        YAML null and stops the launch (TypeError); quote it ('')."""
        try:
            value = yaml.safe_load(text)
        except yaml.YAMLError:
            self.fail(f"<param name='{name}'>: value {text!r} is not YAML")
            return
        scalar = (bool, int, float, str, bytes)
        if isinstance(value, list):
            ok = bool(value) and len({type(v) for v in value}) == 1 and isinstance(value[0], scalar)
        else:
            ok = isinstance(value, scalar)
        if not ok:
            self.fail(
                f"<param name='{name}'>: value {text!r} reads as {value!r}, which launch_ros "
                "refuses (quote an empty string: '')"
            )

    def _tag_include(self, e):
        path = pathlib.Path(self.resolve(e.get("file", "")))
        if not path.is_file():
            self.fail(f"<include file='{e.get('file')}'>: no file {path}")
        for child in e:
            if child.tag != "arg":
                self.fail(f"<include> child <{child.tag}> not allowed")

    def _tag_executable(self, e):
        if not e.get("cmd"):
            self.fail("<executable> needs cmd")


def _check_yaml_launch(checker, data):
    """The YAML frontend: a `launch:` list of {tag: {attributes}} entries."""
    if not isinstance(data, dict) or not isinstance(data.get("launch"), list):
        checker.fail("a YAML launch file is a mapping with a 'launch' list")
        return
    for entry in data["launch"]:
        for tag, attrs in entry.items():
            element = ET.Element(
                tag,
                {k: str(v) for k, v in (attrs or {}).items() if not isinstance(v, (list, dict))},
            )
            for key in ("param", "remap"):
                for item in (attrs or {}).get(key, []) or []:
                    ET.SubElement(element, key, {k: str(v) for k, v in item.items()})
            checker.check_tree(element)


def check_launch_file(path):
    checker = LaunchChecker(path)
    if path.name.endswith(".py"):
        checker.fail("Python launch files are not checked here: write the launch file in XML")
    elif path.suffix == ".xml":
        try:
            root = ET.parse(path).getroot()
        except ET.ParseError as exc:
            checker.fail(
                f"not well-formed XML: {exc} (an XML comment may not contain '--', e.g. --ros-args)"
            )
            return checker
        if root.tag != "launch":
            checker.fail(f"root element is <{root.tag}>, not <launch>")
        checker.check_tree(root)
    elif path.suffix in (".yaml", ".yml"):
        _check_yaml_launch(checker, yaml.safe_load(path.read_text()))
    else:
        checker.fail("not a launch file (.launch.xml, .launch.yaml)")
    for pkg, exe, name, namespace, params in checker.nodes:
        for params_file in params:
            check_params_file(checker, params_file, pkg, exe, name, namespace)
    return checker


def _node_matches(key, fqn):
    """Does a params-file node key (with /** and * wildcards) match the node's full name?"""
    key = key if key.startswith("/") else "/" + key
    pattern = "^" + re.escape(key).replace(r"/\*\*", r"(/[^/]+)*").replace(r"\*", r"[^/]+") + "$"
    return re.match(pattern, fqn) is not None


def entry_point_module(pkg, exe):
    """The node module of console script `exe` of `pkg` (from its installed entry_points.txt;
    after `colcon build --symlink-install` the egg-info is in the build directory its .egg-link
    names): the entry function's `node_module` when it has one (grasp_quality_node.startup's
    entry points start the node's module after the DDS participant), else the entry's module."""
    prefix = package_prefix(pkg)
    site = sorted((prefix / "lib").glob("python3*/site-packages"))
    infos = [i for d in site for i in d.glob("*.egg-info/entry_points.txt")]
    for link in (link for d in site for link in d.glob("*.egg-link")):
        target = pathlib.Path(link.read_text().splitlines()[0].strip())
        infos += sorted(target.glob("*.egg-info/entry_points.txt"))
    for info in infos:
        parser = configparser.ConfigParser()
        parser.read(info)
        if parser.has_option("console_scripts", exe):
            module, _, function = parser.get("console_scripts", exe).partition(":")
            entry = getattr(importlib.import_module(module.strip()), function.strip(), None)
            return getattr(entry, "node_module", module.strip())
    return None


def check_params_file(checker, path, pkg, exe, name, namespace):
    data = yaml.safe_load(path.read_text())
    if not isinstance(data, dict):
        checker.fail(f"{path.name}: not a mapping of node names")
        return
    fqn = "/" + "/".join(p for p in (namespace.strip("/"), name) if p)
    matching = [k for k in data if _node_matches(str(k), fqn)]
    if not matching:
        checker.fail(f"{path.name}: no entry for node {fqn} (keys: {', '.join(map(str, data))})")
        return
    module_name = entry_point_module(pkg, exe)
    declared = None
    if module_name:
        declared = getattr(importlib.import_module(module_name), "PARAMETERS", None)
    for key in matching:
        params = (data[key] or {}).get("ros__parameters")
        if not isinstance(params, dict):
            checker.fail(f"{path.name}: '{key}' has no ros__parameters mapping")
            continue
        if declared is not None:
            unknown = sorted(set(params) - set(declared))
            if unknown:
                checker.fail(
                    f"{path.name}: parameter(s) {', '.join(unknown)} are not declared "
                    f"by {module_name} (declared: {', '.join(declared)})"
                )


def test_every_source_launch_file_is_installed_and_the_required_ones_exist():
    source, installed = launch_files()
    names = sorted(p.name for p in source)
    for required in REQUIRED:
        assert required in names, f"{required} missing from {SOURCE_LAUNCH}"
    assert names == sorted(p.name for p in installed), (
        "source and installed launch files differ: run `bash tools/setup.sh`"
    )
    for src in source:
        assert src.read_bytes() == (package_share(PACKAGE) / "launch" / src.name).read_bytes(), (
            f"installed {src.name} is stale: run `bash tools/setup.sh`"
        )


@pytest.mark.parametrize(
    "name", sorted({p.name for group in launch_files() for p in group}) or REQUIRED
)
def test_launch_file_names_only_what_is_installed(name):
    path = package_share(PACKAGE) / "launch" / name
    assert path.is_file(), f"{name} is not installed: run `bash tools/setup.sh`"
    checker = check_launch_file(path)
    assert not checker.errors, "\n".join(checker.errors)
    assert checker.nodes, f"{name} starts no node"


def test_analyzer_launch_starts_the_analyzer_with_the_shipped_config():
    checker = check_launch_file(package_share(PACKAGE) / "launch" / "analyzer.launch.xml")
    assert not checker.errors, "\n".join(checker.errors)
    [(pkg, exe, name, namespace, params)] = checker.nodes
    assert (pkg, exe, name) == (PACKAGE, "grasp_analyzer", "grasp_analyzer")
    assert [p.name for p in params] == ["analyzer.yaml"]
    assert params[0].read_bytes() == (ROOT / "config" / "analyzer.yaml").read_bytes()


def test_the_checker_catches_mistakes(tmp_path):
    bad = tmp_path / "bad.launch.xml"
    bad.write_text("""<launch>
      <arg name="cfg" default="$(find-pkg-share grasp_quality_node)/config/nope.yaml"/>
      <node pkg="grasp_quality_node" exec="no_such_exec" type="ros1"/>
      <node pkg="no_such_pkg" exec="x"/>
      <node pkg="grasp_quality_node" exec="grasp_analyzer"><param from="$(var cfg)"/></node>
      <node pkg="grasp_quality_node" exec="grasp_analyzer"><param from="$(var nope)"/></node>
      <arg name="empty" default=""/>
      <node pkg="grasp_quality_node" exec="grasp_analyzer">
        <param name="object_frame" value="$(var empty)"/>
      </node>
    </launch>""")
    errors = "\n".join(check_launch_file(bad).errors)
    for text in (
        "no_such_exec",
        "unknown attribute(s) type",
        "no_such_pkg",
        "nope.yaml",
        "$(var nope)",
        "<param name='object_frame'>: value '' reads as None",
    ):
        assert text in errors, text
    params = tmp_path / "p.yaml"
    params.write_text("/**/grasp_analyzer:\n  ros__parameters: {hand: barrett, max_rte: 3.0}\n")
    other = tmp_path / "other.launch.xml"
    other.write_text(f"""<launch>
      <node pkg="grasp_quality_node" exec="grasp_analyzer" namespace="a">
        <param from="{params}"/>
      </node>
      <node pkg="grasp_quality_node" exec="grasp_analyzer" name="other">
        <param from="{params}"/>
      </node>
    </launch>""")
    errors = "\n".join(check_launch_file(other).errors)
    assert "max_rte" in errors and "no entry for node /other" in errors


@pytest.mark.parametrize(
    "name, exe, args",
    [
        ("search.launch.xml", "grasp_search", {"services", "bag_path"}),
        ("search_server.launch.xml", "grasp_search_server", {"services", "bag_directory"}),
        ("analyzer.launch.xml", "grasp_analyzer", {"ignore_unknown_joints"}),
    ],
)
def test_arguments_come_before_the_params_file_so_the_file_wins(name, exe, args):
    """launch_ros applies a node's <param> elements in order, the last value winning: the
    arguments are set first, then the user's params file; the shipped files leave them unset."""
    path = package_share(PACKAGE) / "launch" / name
    (node,) = [n for n in ET.parse(path).getroot().iter("node") if n.get("exec") == exe]
    params = [p for p in node if p.tag == "param"]
    [file_at] = [i for i, p in enumerate(params) if p.get("from")]
    named = {p.get("name"): i for i, p in enumerate(params) if p.get("name")}
    assert args <= set(named), (name, named)
    assert all(named[a] < file_at for a in args), f"{name}: an argument comes after the file"
    checker = check_launch_file(path)
    [(_, _, _, _, files)] = checker.nodes
    shipped = yaml.safe_load(files[0].read_text())
    (values,) = [v["ros__parameters"] for v in shipped.values()]
    assert not args & set(values), (
        f"{files[0].name} sets {args & set(values)}: the argument is dead"
    )


def test_analyzer_launch_exposes_its_topics_as_remaps():
    root = ET.parse(package_share(PACKAGE) / "launch" / "analyzer.launch.xml").getroot()
    remaps = {r.get("from"): r.get("to") for r in root.iter("remap")}
    topics = ("hand_pose", "joint_states", "grasp_quality", "grasp_markers", "closed_joint_states")
    assert set(topics) <= set(remaps)
    assert all(remaps[t] == f"$(var {t})" for t in topics)
