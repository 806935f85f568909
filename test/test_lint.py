"""The repository's habits, checked by `make test`: ruff (lint and format, settings in
pyproject.toml), the import contracts (import-linter: the core never imports ROS, its stages
import only downwards) and type hints on every public function of the core and the ROS layer.
Each test fails with the tool's own report."""

from __future__ import annotations

import ast
import os
import pathlib
import subprocess
import sys

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
SOURCE = ROOT / "src" / "grasp_quality_node"
BIN = pathlib.Path(sys.executable).parent

#: Modules whose hints are still to come (none: the search's rewrite, issue 12, has them).
HINTS_PENDING: set[str] = set()


def _run(*argv: str, env: dict | None = None) -> subprocess.CompletedProcess:
    tool = BIN / argv[0]
    if not tool.is_file():
        pytest.fail(f"{argv[0]} is not installed in {BIN} (requirements-core.txt)")
    return subprocess.run(
        [str(tool), *argv[1:]], cwd=ROOT, capture_output=True, text=True, env=env, timeout=120
    )


def test_ruff_check_is_clean():
    out = _run("ruff", "check", "--no-cache", ".")
    assert out.returncode == 0, out.stdout + out.stderr


def test_ruff_format_is_clean():
    out = _run("ruff", "format", "--check", "--no-cache", ".")
    assert out.returncode == 0, out.stdout + out.stderr


def test_import_contracts_are_kept():
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(
        [str(SOURCE)] + ([env["PYTHONPATH"]] if env.get("PYTHONPATH") else [])
    )
    out = _run("lint-imports", "--no-cache", env=env)
    assert out.returncode == 0, out.stdout + out.stderr


def _public_functions(tree: ast.Module):
    """(name, def, is_method) of the module's public functions and the public methods (and
    __init__) of its public classes; nested functions are private by position."""
    for node in tree.body:
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            if not node.name.startswith("_"):
                yield node.name, node, False
        elif isinstance(node, ast.ClassDef) and not node.name.startswith("_"):
            for item in node.body:
                if isinstance(item, (ast.FunctionDef, ast.AsyncFunctionDef)) and (
                    not item.name.startswith("_") or item.name == "__init__"
                ):
                    yield f"{node.name}.{item.name}", item, True


def _unannotated(fn: ast.FunctionDef, method: bool) -> list[str]:
    args = fn.args
    params = args.posonlyargs + args.args + args.kwonlyargs
    static = any(isinstance(d, ast.Name) and d.id == "staticmethod" for d in fn.decorator_list)
    if method and not static and params:
        params = params[1:]  # self / cls
    missing = [p.arg for p in params if p.annotation is None]
    missing += [f"*{a.arg}" for a in (args.vararg, args.kwarg) if a and a.annotation is None]
    if fn.returns is None and fn.name != "__init__":
        missing.append("return")
    return missing


def test_public_functions_have_type_hints():
    problems = []
    for package in ("grasp_quality", "grasp_quality_node"):
        for path in sorted((SOURCE / package).rglob("*.py")):
            rel = path.relative_to(SOURCE).as_posix()
            if rel in HINTS_PENDING:
                continue
            for name, fn, method in _public_functions(ast.parse(path.read_text())):
                missing = _unannotated(fn, method)
                if missing:
                    problems.append(f"{rel}:{fn.lineno}: {name}: no hint for {', '.join(missing)}")
    assert not problems, "public functions without type hints:\n" + "\n".join(problems)
