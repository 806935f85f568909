"""The installed models, known by id: hands, objects and the friction table, loaded once.

Where the files are is `grasp_quality.model.locations` (roots, ids, the friction table's path);
this module loads them and caches them until a file changes.
"""

from __future__ import annotations

from functools import lru_cache
from pathlib import Path

from grasp_quality.errors import GraspInputError
from grasp_quality.model.hand import Hand
from grasp_quality.model.hand_loader import load_hand
from grasp_quality.model.locations import (
    MATERIALS_ENV,
    MODEL_PATH_ENV,
    PROFILE_NAME,
    hand_ids,
    hand_paths,
    materials_path,
    model_roots,
    object_ids,
    object_path,
)
from grasp_quality.model.materials import load_friction_table
from grasp_quality.model.objects import GraspObject, load_object

__all__ = [
    "MATERIALS_ENV",
    "MODEL_PATH_ENV",
    "PROFILE_NAME",
    "hand_ids",
    "hand_paths",
    "materials_path",
    "model_roots",
    "object_ids",
    "object_path",
    "load_hand_by_id",
    "load_object_by_id",
    "clear_caches",
]


def _stamp(*paths: Path) -> tuple:
    """Cache key part that changes when a file changes."""
    out = []
    for p in paths:
        st = p.stat()
        out.append((str(p), st.st_mtime_ns, st.st_size))
    return tuple(out)


def load_hand_by_id(hand_id: str, materials: Path | None = None) -> Hand:
    """The hand `hand_id` (a `grasp_quality.model.hand.Hand`), loaded once and cached; its link
    materials are checked against the friction table `materials` (default: the one in use)."""
    urdf, profile = hand_paths(hand_id)
    mats = Path(materials) if materials else materials_path()
    return _load_hand_cached(hand_id, urdf, profile, mats, _stamp(urdf, profile, mats))


def load_object_by_id(object_id: str, materials: Path | None = None) -> GraspObject:
    """The object `object_id` (a `grasp_quality.model.objects.GraspObject`), loaded once and cached;
    its material is checked against the friction table `materials` (default: the one in use)."""
    path = object_path(object_id)
    mats = Path(materials) if materials else materials_path()
    return _load_object_cached(object_id, path, mats, _stamp(path, mats))


@lru_cache(maxsize=32)
def _load_hand_cached(hand_id, urdf, profile, mats, _stamp):
    hand = load_hand(urdf, profile, friction_table=load_friction_table(mats))
    if hand.id != hand_id:
        raise GraspInputError(
            f"{profile}: id '{hand.id}' differs from its directory "
            f"name '{hand_id}' (the id requests use)"
        )
    return hand


@lru_cache(maxsize=32)
def _load_object_cached(object_id, path, mats, _stamp):
    obj = load_object(path, friction_table=load_friction_table(mats))
    if obj.id != object_id:
        raise GraspInputError(
            f"{path}: id '{obj.id}' differs from its directory name "
            f"'{object_id}' (the id requests use)"
        )
    return obj


def clear_caches() -> None:
    """Forget the loaded models (for tests, or after editing model files in place)."""
    _load_hand_cached.cache_clear()
    _load_object_cached.cache_clear()
