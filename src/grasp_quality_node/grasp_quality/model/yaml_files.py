"""The one YAML reader of the core: every model and config file (grasp profiles, object YAMLs,
the friction table, config/examples.yaml, search params files) is read here, at a bounded cost.

    data = load_yaml(path)                    # OSError, or YAMLError (a YamlLimitError too)
    data = parse_yaml(text)                    # the same limits for text already in memory

Before anything is parsed the file's size is checked (MAX_MODEL_FILE_BYTES; only that many bytes
plus one are read). While it is composed, aliases (``*name``) are counted (MAX_YAML_ALIASES), the
nesting of collections measured (MAX_YAML_DEPTH) and the size of the document with every alias
expanded counted in nodes (MAX_YAML_NODES): an alias "bomb" (each line repeating the previous
one nine times: 72 aliases in 8 lines, 43 million nodes expanded) is refused while it is
composed, before any value is built, instead of costing seconds and megabytes in the server.
The loader is PyYAML's safe loader (no Python tags); `unique_keys=True` also refuses a key
repeated within one mapping (PyYAML keeps the last). Numbers with an exponent are floats as in
YAML 1.2 (PyYAML's YAML 1.1 reads ``3e-5`` and ``1.2e3`` as strings).

Errors are `yaml.YAMLError` (the limits: `YamlLimitError`, a subclass) or OSError, so a caller
wraps both in its GraspInputError naming the file, as it did for `yaml.safe_load`.
"""

from __future__ import annotations

import os
import re
from pathlib import Path

import yaml

from grasp_quality.defaults import (
    MAX_MODEL_FILE_BYTES,
    MAX_YAML_ALIASES,
    MAX_YAML_DEPTH,
    MAX_YAML_NODES,
)


class YamlLimitError(yaml.YAMLError):
    """A YAML file over one of the limits (size, aliases, depth); the message says which."""


class _BoundedLoader(yaml.SafeLoader):
    """SafeLoader counting aliases and collection depth while composing (before construction)."""

    max_aliases = MAX_YAML_ALIASES
    max_depth = MAX_YAML_DEPTH
    max_nodes = MAX_YAML_NODES

    def __init__(self, stream):
        super().__init__(stream)
        self._aliases = 0
        self._depth = 0
        self._sizes = {}  # id(node) -> nodes in it with every alias expanded

    def compose_node(self, parent, index):
        mark = self.peek_event().start_mark
        if self.check_event(yaml.AliasEvent):
            self._aliases += 1
            if self._aliases > self.max_aliases:
                raise YamlLimitError(
                    f"more than {self.max_aliases} aliases (*name){_where(mark)}: refused "
                    f"(an alias bomb multiplies the document's size with every level)"
                )
            return super().compose_node(parent, index)  # the anchored node: sized already
        collection = self.check_event(yaml.SequenceStartEvent, yaml.MappingStartEvent)
        if collection:
            self._depth += 1
            if self._depth > self.max_depth:
                raise YamlLimitError(
                    f"collections nested deeper than {self.max_depth} levels{_where(mark)}"
                )
        try:
            node = super().compose_node(parent, index)
        finally:
            if collection:
                self._depth -= 1
        size = 1
        if isinstance(node, yaml.SequenceNode):
            size += sum(self._sizes.get(id(c), 1) for c in node.value)
        elif isinstance(node, yaml.MappingNode):
            size += sum(
                self._sizes.get(id(k), 1) + self._sizes.get(id(v), 1) for k, v in node.value
            )
        if size > self.max_nodes:
            raise YamlLimitError(
                f"more than {self.max_nodes} values with its aliases expanded{_where(mark)}: "
                f"refused (an alias bomb)"
            )
        self._sizes[id(node)] = size
        return node


# YAML 1.2's floats that YAML 1.1 (PyYAML) reads as strings: an exponent without a dot or
# without a sign (mass: 3e-5, density: 1.2e3)
_BoundedLoader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9][0-9_]*(?:\.[0-9_]*)?|\.[0-9][0-9_]*)[eE][-+]?[0-9]+$"),
    list("-+0123456789."),
)


class _UniqueKeyLoader(_BoundedLoader):
    """_BoundedLoader that also rejects a key repeated within one mapping."""


def _mapping_unique(loader, node, deep=False):
    seen = set()
    for key_node, _ in node.value:
        key = loader.construct_object(key_node, deep=deep)
        try:
            hash(key)
        except TypeError:
            raise yaml.constructor.ConstructorError(
                "while constructing a mapping", None, "found unhashable key", key_node.start_mark
            ) from None
        if key in seen:
            raise yaml.constructor.ConstructorError(
                None, None, f"key {key!r:.80} repeated in one mapping", key_node.start_mark
            )
        seen.add(key)
    return loader.construct_mapping(node, deep)


_UniqueKeyLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _mapping_unique)


def _where(mark) -> str:
    return f" (line {mark.line + 1}, column {mark.column + 1})" if mark is not None else ""


def read_limited(path: str | os.PathLike, max_bytes: int = MAX_MODEL_FILE_BYTES) -> bytes:
    """The bytes of the file `path`, at most `max_bytes` (YamlLimitError beyond: only
    `max_bytes` + 1 bytes are ever read, so a huge file or a device costs nothing)."""
    with open(path, "rb") as fh:
        try:
            size = os.fstat(fh.fileno()).st_size
        except OSError:
            size = 0
        if size > max_bytes:
            raise YamlLimitError(f"{size} bytes, more than the {max_bytes} a model file may have")
        data = fh.read(max_bytes + 1)
    if len(data) > max_bytes:
        raise YamlLimitError(f"more than the {max_bytes} bytes a model file may have")
    return data


def check_size(path: str | os.PathLike, max_bytes: int = MAX_MODEL_FILE_BYTES) -> None:
    """YamlLimitError when the file `path` is larger than `max_bytes` (OSError if unreadable);
    for files parsed elsewhere (a URDF)."""
    size = os.stat(path).st_size
    if size > max_bytes:
        raise YamlLimitError(f"{size} bytes, more than the {max_bytes} a model file may have")


def parse_yaml(
    text: str | bytes, *, unique_keys: bool = False, max_bytes: int = MAX_MODEL_FILE_BYTES
) -> object:
    """The value of one YAML document (str or bytes), parsed within the limits."""
    if len(text) > max_bytes:
        raise YamlLimitError(f"{len(text)} characters, more than the {max_bytes} allowed")
    loader = (_UniqueKeyLoader if unique_keys else _BoundedLoader)(text)
    try:
        return loader.get_single_data()
    except yaml.MarkedYAMLError as e:  # PyYAML's message spans lines (with a snippet)
        raise yaml.YAMLError(_one_line(e)) from None
    finally:
        loader.dispose()


def _one_line(e: yaml.MarkedYAMLError) -> str:
    """A PyYAML parse error as one line: what went wrong (and while doing what), and where."""
    parts = [p for p in (e.context, e.problem) if p]
    return ": ".join(parts or ["invalid YAML"]) + _where(e.problem_mark or e.context_mark)


def load_yaml(
    path: str | os.PathLike, *, unique_keys: bool = False, max_bytes: int = MAX_MODEL_FILE_BYTES
) -> object:
    """The value of the YAML file `path` (see the module docstring for the limits)."""
    return parse_yaml(
        read_limited(Path(path), max_bytes), unique_keys=unique_keys, max_bytes=max_bytes
    )
