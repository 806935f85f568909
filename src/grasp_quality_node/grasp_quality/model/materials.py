"""The material friction table: static Coulomb mu for pairs of contact materials.

The table lives in a YAML file (the shipped one is `config/materials.yaml`, GraspIt's numbers):

    static_friction:
      rubber:  {rubber: 2.0, plastic: 1.0}
      plastic: {plastic: 0.3}

Each pair is listed once, in either order; a pair given in both orders must agree. Every pair of
the materials the file names must have a value, so a loaded table is complete: `mu(a, b)` only
fails for a material the file does not know. mu is dimensionless, >= 0 (0: frictionless).
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from types import MappingProxyType

import yaml

from grasp_quality.errors import GraspInputError
from grasp_quality.model.locations import materials_path
from grasp_quality.model.yaml_files import load_yaml
from grasp_quality.validate import coefficient as _coefficient
from grasp_quality.validate import excerpt

#: tolerance when a pair is given in both orders
_AGREE_TOL = 1e-12


@dataclass(frozen=True, eq=False)
class FrictionTable:
    """Static friction coefficients, symmetric.

    materials: the known material names, sorted.
    coefficients: read-only mapping (a, b) -> mu holding both orders of every pair.
    source: the file the table was read from (None when built in code).
    """

    materials: tuple[str, ...]
    coefficients: Mapping[tuple[str, str], float]
    source: Path | None = None

    def mu(self, a: str, b: str) -> float:
        """Static friction coefficient between materials `a` and `b` (symmetric)."""
        try:
            return self.coefficients[(a, b)]
        except (KeyError, TypeError):
            pass
        unknown = [m for m in (a, b) if m not in self.materials]
        where = f" in {self.source}" if self.source is not None else ""
        what = (
            f"unknown material(s) {', '.join(repr(m) for m in dict.fromkeys(unknown))}"
            if unknown
            else "no coefficient for this pair"
        )
        raise GraspInputError(
            f"no friction coefficient for materials {excerpt(a)} and {excerpt(b)}{where}: {what}; "
            f"known materials: {', '.join(self.materials)}"
        )

    def __contains__(self, material: object) -> bool:
        return material in self.materials

    @classmethod
    def from_pairs(
        cls,
        pairs: Mapping[tuple[str, str], float],
        source: Path | None = None,
        *,
        require_complete: bool = True,
    ) -> FrictionTable:
        """Build (and validate) a table from {(a, b): mu}; `source` names it in errors."""
        where = str(source) if source is not None else "friction table"
        coef: dict[tuple[str, str], float] = {}
        for key, value in pairs.items():
            a, b = key
            for m in (a, b):
                if not isinstance(m, str) or not m:
                    raise GraspInputError(
                        f"{where}: material names must be non-empty strings, got {excerpt(m)}"
                    )
            mu = _coefficient(value, f"{where}: static_friction {a} / {b}")
            for k in ((a, b), (b, a)):
                if k in coef and abs(coef[k] - mu) > _AGREE_TOL:
                    raise GraspInputError(
                        f"{where}: the pair {a} / {b} is given twice with different values "
                        f"({coef[k]} and {mu}); the table is symmetric"
                    )
                coef[k] = mu
        materials = tuple(sorted({m for k in coef for m in k}))
        if not materials:
            raise GraspInputError(f"{where}: no friction coefficients")
        if require_complete:
            missing = [
                f"{a} / {b}"
                for i, a in enumerate(materials)
                for b in materials[i:]
                if (a, b) not in coef
            ]
            if missing:
                raise GraspInputError(
                    f"{where}: missing friction coefficient(s) for {', '.join(missing)}"
                )
        return cls(materials, MappingProxyType(coef), source)


def load_friction_table(path: str | Path | None = None) -> FrictionTable:
    """Load (once: cached per file and modification time) the friction table at `path`.

    path None: the installed table (`grasp_quality.model.registry.materials_path()`).
    Raises GraspInputError naming the file for an unreadable or invalid table.
    """
    if path is None:
        path = materials_path()
    path = Path(path)
    try:
        st = os.stat(path)
    except OSError as e:
        raise GraspInputError(f"friction table {path}: cannot read it: {e}") from e
    return _load_cached(str(path.resolve()), st.st_mtime_ns, st.st_size)


@lru_cache(maxsize=16)
def _load_cached(path: str, _mtime_ns: int, _size: int) -> FrictionTable:
    p = Path(path)
    try:
        data = load_yaml(p, unique_keys=True)  # a key repeated in one mapping is an error
    except (OSError, yaml.YAMLError) as e:
        raise GraspInputError(f"friction table {p}: cannot read it: {e}") from e
    if not isinstance(data, dict) or "static_friction" not in data:
        raise GraspInputError(
            f"{p}: a friction table is a YAML mapping with a 'static_friction' key"
        )
    rows = data["static_friction"]
    if not isinstance(rows, dict) or not rows:
        raise GraspInputError(
            f"{p}: 'static_friction' must be a mapping material -> {{material: mu}}"
        )
    pairs: dict[tuple[str, str], float] = {}
    for a, row in rows.items():
        if not isinstance(row, dict):
            raise GraspInputError(
                f"{p}: static_friction: row {excerpt(a)} must be a mapping material -> mu"
            )
        for b, mu in row.items():
            a_s, b_s = str(a), str(b)
            # duplicates across rows (a: {b: x} and b: {a: y}) are checked in from_pairs
            key = (a_s, b_s) if (b_s, a_s) not in pairs else (b_s, a_s)
            if key in pairs:
                mu_v = _coefficient(mu, f"{p}: static_friction {a_s} / {b_s}")
                if abs(pairs[key] - mu_v) > _AGREE_TOL:
                    raise GraspInputError(
                        f"{p}: the pair {a_s} / {b_s} is given twice with different values "
                        f"({pairs[key]} and {mu_v}); the table is symmetric"
                    )
                continue
            pairs[key] = _coefficient(mu, f"{p}: static_friction {a_s} / {b_s}")
    return FrictionTable.from_pairs(pairs, p)
