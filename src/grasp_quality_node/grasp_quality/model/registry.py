"""The models, known by id: hands, objects and the friction table, loaded once.

Where the files are is `grasp_quality.model.locations` (roots, ids, the friction table's path);
this module loads them and caches them until a file changes.

Objects may also be registered at runtime, in memory (`register_object(GraspObject)`, e.g. from
the analyzer's register_object service): `load_object_by_id` and so every Engine of the process
then find them like installed ones. An installed id cannot be registered; registering an id
again replaces it; at most MAX_REGISTERED_OBJECTS are held, the oldest registration dropped
when one more comes.
"""

from __future__ import annotations

import threading
from collections import OrderedDict
from functools import lru_cache
from pathlib import Path

from grasp_quality.defaults import MAX_REGISTERED_OBJECTS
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
from grasp_quality.validate import is_model_id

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
    "register_object",
    "registered_object",
    "registered_object_ids",
    "unregister_object",
]

_registered: OrderedDict[str, GraspObject] = OrderedDict()  # id -> object, oldest first
_registered_lock = threading.Lock()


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
    key = (hand_id, urdf, profile, mats)
    with _hands_lock:
        held = _hands.get(key)
    if held is not None:
        stamp, hand = held
        try:
            if _stamp(urdf, profile, mats, *hand.sources) == stamp:
                return hand
        except OSError:  # an included file is gone: load again, and say so
            pass
    files = _stamp(urdf, profile, mats)  # before the load: a change during it reloads
    hand = _load_hand(hand_id, urdf, profile, mats)
    try:
        stamp = files + _stamp(*hand.sources)
    except OSError:  # an included file went away since: load again next time
        stamp = None
    with _hands_lock:
        _hands.pop(key, None)
        _hands[key] = (stamp, hand)
        while len(_hands) > MAX_CACHED_HANDS:
            _hands.popitem(last=False)
    return hand


def load_object_by_id(object_id: str, materials: Path | None = None) -> GraspObject:
    """The object `object_id` (a `grasp_quality.model.objects.GraspObject`): a registered one,
    else the installed one, loaded once and cached; its material is checked against the friction
    table `materials` (default: the one in use)."""
    registered = registered_object(object_id) if isinstance(object_id, str) else None
    if registered is not None:
        mats = Path(materials) if materials else materials_path()
        table = load_friction_table(mats)
        if registered.material not in table.materials:
            raise GraspInputError(
                f"registered object '{object_id}': material '{registered.material}' is not in "
                f"the friction table {mats}"
            )
        return registered
    try:
        path = object_path(object_id)
    except GraspInputError as exc:
        if not is_model_id(object_id):
            raise  # an invalid id: no id can be registered under it either
        ids = registered_object_ids()
        runtime = f"registered at runtime: {', '.join(ids)}" if ids else "none registered"
        raise GraspInputError(f"{exc}; {runtime} (register_object)") from None
    mats = Path(materials) if materials else materials_path()
    return _load_object_cached(object_id, path, mats, _stamp(path, mats))


#: hands held loaded: (id, URDF, profile, friction table) -> (the files' stamp, Hand); a hand
#: is loaded again when one of its files (the URDF, the profile, the friction table, a xacro
#: file's includes) changes
_hands: OrderedDict = OrderedDict()
_hands_lock = threading.Lock()
MAX_CACHED_HANDS = 32


def _load_hand(hand_id, urdf, profile, mats):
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


def register_object(obj: GraspObject, *, limit: int = MAX_REGISTERED_OBJECTS) -> tuple[str, ...]:
    """Hold `obj` in memory under `obj.id` (checked already: `objects.object_from_mesh`).
    GraspInputError when an installed object has that id. Returns the ids dropped to stay
    within `limit` (oldest first)."""
    if obj.id in object_ids():
        raise GraspInputError(
            f"object id '{obj.id}' is an installed object: choose another id "
            f"(installed objects cannot be replaced at runtime)"
        )
    dropped = []
    with _registered_lock:
        _registered.pop(obj.id, None)
        _registered[obj.id] = obj
        while len(_registered) > max(1, int(limit)):
            dropped.append(_registered.popitem(last=False)[0])
    return tuple(dropped)


def unregister_object(object_id: str) -> bool:
    """Forget a registered object; False when none had that id."""
    with _registered_lock:
        return _registered.pop(object_id, None) is not None


def registered_object(object_id: str) -> GraspObject | None:
    """The object registered at runtime under `object_id`, or None."""
    with _registered_lock:
        return _registered.get(object_id)


def registered_object_ids() -> tuple[str, ...]:
    """Ids of the objects registered at runtime, oldest first."""
    with _registered_lock:
        return tuple(_registered)


def clear_caches() -> None:
    """Forget the loaded models (for tests, or after editing model files in place)."""
    with _hands_lock:
        _hands.clear()
    _load_object_cached.cache_clear()
