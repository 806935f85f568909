"""Reading a hand from its files: the URDF (parsed with yourdfpy) and the grasp profile.

`load_hand` composes a few readers, each of one part of the files: `_read_urdf` (well-formed
XML, then yourdfpy), `_read_profile` (a YAML mapping), `_read_joints` (joints, limits, mimic
couplings), `_read_links` (collision shapes and materials), `_read_fingers` (the profile's
fingers, checked against the joints) and `_read_colors` (the links' colours in drawings).
The file format is described in `grasp_quality.model.hand`. Every error names the file and the
element at fault.
"""

from __future__ import annotations

import glob
import math
import os
import re
from collections.abc import Iterable
from dataclasses import replace
from pathlib import Path
from types import MappingProxyType
from urllib.parse import unquote

import numpy as np

from grasp_quality import validate
from grasp_quality.defaults import DEFAULT_LINK_COLOR, FINGER_PALETTE, PALM_COLOR
from grasp_quality.errors import GraspInputError
from grasp_quality.model.hand import (
    CLOSES_TOWARD,
    MOVABLE_TYPES,
    SUPPORTED_TYPES,
    Finger,
    Hand,
    Joint,
    Link,
    _followers,
    _subtree,
)
from grasp_quality.model.locations import confined, good_urdf_value
from grasp_quality.model.materials import FrictionTable
from grasp_quality.model.shapes import (
    Shape,
    box_shape,
    cylinder_shape,
    load_mesh,
    mesh_shape,
    sphere_shape,
)
from grasp_quality.model.xacro_files import XACRO_SUFFIXES, is_xacro, xacro_args
from grasp_quality.model.xacro_files import expand as expand_xacro
from grasp_quality.model.yaml_files import check_size, load_yaml

#: a ROS package name (REP 144's, with the upper case and '-' that vendors' packages use)
PACKAGE_NAME = re.compile(r"[A-Za-z0-9_][A-Za-z0-9_-]*")
#: environment variables searched for `package://` URIs (see `package_dirs`)
ROS_PACKAGE_PATH_ENV = "ROS_PACKAGE_PATH"


def package_dirs(pkg: str, urdf_path: Path) -> tuple[list[Path], list[str]]:
    """Candidate directories of ROS package `pkg` for a URDF, in search order, and a description
    of every place searched (for the error when none exists):

    1. an ancestor directory of the URDF named `pkg` (a source or share layout);
    2. the model roots (`locations.model_roots`): a root named `pkg`, or `<root>/<pkg>`, or
       `<root>/<repo>/<pkg>` holding a package.xml (a cloned repository of packages);
    3. the ament index of the running install: `<prefix>/share/<pkg>` for each prefix of
       AMENT_PREFIX_PATH;
    4. ROS_PACKAGE_PATH: each entry named `pkg`, or `<entry>/<pkg>`.
    """
    from grasp_quality.model.locations import model_roots  # local: no import cycle

    if not isinstance(pkg, str) or not PACKAGE_NAME.fullmatch(pkg):
        # a name, never a path: '..' or '/' joined to a root would leave it (and a package's
        # directory is a place its files may come from)
        raise GraspInputError(
            f"{urdf_path}: package {validate.excerpt(pkg)} is not a package name (letters, "
            "digits, '_' and '-')"
        )
    found, looked = [], []
    ancestors = [p for p in urdf_path.resolve().parents if p.name == pkg]
    found += ancestors
    looked += [str(a) for a in ancestors] or [f"the URDF's parent directories (none named '{pkg}')"]
    for root in model_roots():
        for c in ([root] if root.name == pkg else []) + [root / pkg]:
            found.append(c)
            looked.append(str(c))
        # a cloned repository of several packages: <root>/<repo>/<pkg>/package.xml
        found += sorted(p.parent for p in root.glob(f"*/{glob.escape(pkg)}/package.xml"))
        looked.append(f"{root}/*/{pkg}/package.xml")
    for prefix in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep):
        if prefix.strip():
            c = Path(prefix) / "share" / pkg
            found.append(c)
            looked.append(str(c))
    for entry in os.environ.get(ROS_PACKAGE_PATH_ENV, "").split(os.pathsep):
        if entry.strip():
            e = Path(entry)
            for c in ([e] if e.name == pkg else []) + [e / pkg]:
                found.append(c)
                looked.append(str(c))
    if not os.environ.get("AMENT_PREFIX_PATH", "").strip():
        looked.append("AMENT_PREFIX_PATH (not set)")
    if not os.environ.get(ROS_PACKAGE_PATH_ENV, "").strip():
        looked.append(f"{ROS_PACKAGE_PATH_ENV} (not set)")
    return [c for c in found if c.is_dir()], [x for x in looked if x]


def _resolve_mesh_path(filename: str, urdf_path: Path, where: str = "") -> tuple[Path, Path | None]:
    """(path, package directory) of a mesh URI: package://pkg/rel (see `package_dirs`; the
    first package directory holding `rel` wins, else the first one found), file://abs,
    absolute or relative to the URDF's directory (package directory None). An unknown package
    is a GraspInputError naming it and every place searched."""
    if filename.startswith("file://"):
        # file://[host]/path: the host empty or localhost; the path percent-decoded ('#' and
        # '?' are file name characters here, as ROS's resource_retriever reads them)
        host, slash, path = filename[len("file://") :].partition("/")
        if host not in ("", "localhost") or not slash:
            raise GraspInputError(
                f"{where or urdf_path}: mesh URI {filename!r} names host {host!r}: only local "
                "files (file:///abs/path or file://localhost/abs/path; a path relative to the "
                "URDF is written without file://)"
            )
        return Path(unquote("/" + path)), None
    if filename.startswith("package://"):
        rest = filename[len("package://") :]
        pkg, _, rel = rest.partition("/")
        if not pkg or not rel:
            raise GraspInputError(
                f"{where or urdf_path}: mesh URI {filename!r} has no package/path"
            )
        dirs, looked = package_dirs(pkg, urdf_path)
        for d in dirs:
            if (d / rel).is_file():
                return d / rel, d
        if dirs:
            return dirs[0] / rel, dirs[
                0
            ]  # the package exists, the file does not: load_mesh says so
        raise _no_package(f"{where or urdf_path}: package '{pkg}' of mesh URI {filename!r}", looked)
    p = Path(filename)
    return (p if p.is_absolute() else urdf_path.parent / p), None


def _link_shapes(ylink, urdf_path: Path) -> tuple[Shape, ...]:
    shapes = []
    for k, col in enumerate(ylink.collisions):
        origin = np.eye(4) if col.origin is None else np.asarray(col.origin, dtype=float)
        g = col.geometry
        where = f"{urdf_path}: link '{ylink.name}': collision {k}"
        try:
            if g is None:
                raise GraspInputError(f"{where}: no geometry")
            if g.box is not None:
                shapes.append(box_shape(g.box.size, origin))
            elif g.cylinder is not None:
                shapes.append(cylinder_shape(g.cylinder.radius, g.cylinder.length, origin))
            elif g.sphere is not None:
                shapes.append(sphere_shape(g.sphere.radius, origin))
            elif g.mesh is not None:
                if not g.mesh.filename:
                    raise GraspInputError(f"{where}: <mesh> without filename")
                what = f"{urdf_path}: link '{ylink.name}': collision mesh '{g.mesh.filename}'"
                where_mesh = f"{urdf_path}: link '{ylink.name}': collision mesh"
                path, package = _resolve_mesh_path(g.mesh.filename, urdf_path, what)
                m = load_mesh(
                    confined(path, urdf_path, where_mesh, root=package),
                    what,
                    process=True,
                )
                shapes.append(mesh_shape(m, origin, g.mesh.scale))
            else:
                raise GraspInputError(f"{where}: empty <geometry>")
        except GraspInputError:
            raise
        except (ValueError, TypeError) as e:
            raise GraspInputError(f"{where}: {e}") from e
    return tuple(shapes)


def _known_materials(friction_table) -> set[str] | None:
    """Material names of a FrictionTable (or of a collection of names); None: no check."""
    if friction_table is None:
        return None
    return {str(m) for m in getattr(friction_table, "materials", friction_table)}


def _check_material(material: str, known, where: str):
    if known is not None and material not in known:
        raise GraspInputError(
            f"{where}: unknown material '{material}'; known: {', '.join(sorted(known))}"
        )


def load_hand(
    urdf_path: str | Path,
    profile_path: str | Path,
    friction_table: FrictionTable | Iterable[str] | None = None,
) -> Hand:
    """Load a hand from its URDF and grasp profile.

    `friction_table`: a `FrictionTable` (or any collection of material names); when given, every
    link's material must be known to it.
    """
    urdf_path, profile_path = Path(urdf_path), Path(profile_path)
    if not urdf_path.is_file():
        raise GraspInputError(f"hand URDF {urdf_path} does not exist")
    if not profile_path.is_file():
        raise GraspInputError(f"grasp profile {profile_path} does not exist")
    prof = _read_profile(profile_path)
    robot, sources = _read_urdf(urdf_path, xacro_args(prof.get("xacro_args"), str(profile_path)))
    ylinks = {}
    for yl in robot.links:
        if yl.name in ylinks:
            raise GraspInputError(f"{urdf_path}: link '{yl.name}' defined twice")
        ylinks[yl.name] = yl
    joints = _read_joints(robot, ylinks, urdf_path)
    base_link = _profile_link(prof, "base_link", ylinks, profile_path, urdf_path)
    palm_link = (
        _profile_link(prof, "palm_link", ylinks, profile_path, urdf_path, required=False)
        or base_link
    )
    # the hand is base_link and what hangs below it: links above or beside it (a world link,
    # an arm's, a mount's; a vendor's URDF rooted above the hand) are not part of the hand
    below = set(_subtree(joints, base_link))
    if len(below) < len(ylinks):
        ylinks = {ln: yl for ln, yl in ylinks.items() if ln in below}
        joints = {n: j for n, j in joints.items() if j.parent in below and j.child in below}
        for j in joints.values():
            if j.mimic is not None and j.mimic[0] not in joints:
                raise GraspInputError(
                    f"{urdf_path}: joint '{j.name}' mimics '{j.mimic[0]}', which is not below "
                    f"the profile's base_link '{base_link}'"
                )
    if palm_link not in below:
        raise GraspInputError(
            f"{profile_path}: palm_link '{palm_link}' is not below base_link '{base_link}'"
        )
    links = _read_links(ylinks, prof, _known_materials(friction_table), profile_path, urdf_path)
    fingers, joints = _read_fingers(prof, joints, profile_path, urdf_path)
    _check_touch(links, fingers, base_link, urdf_path)
    colors = _read_colors(prof, joints, fingers, (base_link, palm_link), ylinks, profile_path)
    links = {name: replace(link, color=colors[name]) for name, link in links.items()}
    hid = str(prof.get("id") or profile_path.resolve().parent.name)
    return Hand(
        hid,
        base_link,
        palm_link,
        MappingProxyType(links),
        MappingProxyType(joints),
        fingers,
        urdf_path,
        profile_path,
        sources,
    )


def _check_touch(links: dict[str, Link], fingers, base_link: str, urdf_path: Path) -> None:
    """Every finger moves a link with collision geometry (else it closes through the object and
    the grasp has no contacts, silently); a URDF with <visual> geometry only is named so."""
    if not any(link.shapes for link in links.values()):
        raise GraspInputError(
            f"{urdf_path}: no link below base_link '{base_link}' has <collision> geometry "
            "(only <visual>?): the hand cannot touch an object; add <collision> elements (the "
            "visual meshes, or simpler shapes) to the finger links"
        )
    for f in fingers:
        if not any(links[ln].shapes for ln in f.links):
            raise GraspInputError(
                f"{urdf_path}: finger '{f.name}': none of the links its closing joint "
                f"'{f.closing_joint}' moves ({', '.join(f.links)}) has <collision> geometry: it "
                "would close through the object"
            )


def _read_urdf(urdf_path: Path, args: dict[str, str] | None = None):
    """The yourdfpy robot of a well-formed URDF (yourdfpy recovers from malformed XML silently:
    lxml refuses it first); a file over MAX_MODEL_FILE_BYTES is refused unread. A xacro file
    (`xacro_files.is_xacro`) is expanded first, with `args` (the profile's xacro_args).
    Returns (robot, the other files read: a xacro file's includes)."""
    import io

    import yourdfpy  # local: keeps `import grasp_quality` light
    from lxml import etree

    label, source, sources = str(urdf_path), lambda: str(urdf_path), ()
    try:
        check_size(urdf_path)
    except Exception as e:
        raise GraspInputError(f"{urdf_path}: {e}") from e
    if is_xacro(urdf_path):
        text, sources = expand_xacro(
            urdf_path, args or {}, lambda pkg: _package_dir(pkg, urdf_path), str(urdf_path)
        )
        label, source = f"{urdf_path} (as expanded by xacro)", lambda: io.BytesIO(text)
    elif args:
        raise GraspInputError(
            f"{urdf_path}: the profile gives xacro_args, but this is no xacro file (a name "
            f"ending in {', '.join(XACRO_SUFFIXES)})"
        )
    try:
        tree = etree.parse(source())
    except Exception as e:
        raise GraspInputError(f"{label}: not well-formed XML: {e}") from e
    _check_urdf_text(tree, urdf_path, label)
    try:
        model = yourdfpy.URDF.load(
            source(),
            build_scene_graph=False,
            load_meshes=False,
            build_collision_scene_graph=False,
            load_collision_meshes=False,
        )
    except KeyError as e:  # yourdfpy reads a required attribute that is not there
        raise GraspInputError(
            f"{label}: cannot parse URDF: an element lacks its required attribute {e} "
            "(e.g. <robot name=...>, <link name=...>)"
        ) from e
    except Exception as e:  # lxml / yourdfpy parse errors
        raise GraspInputError(f"{label}: cannot parse URDF: {e}") from e
    return model.robot, sources


def _package_dir(pkg: str, urdf_path: Path) -> Path:
    """The directory of ROS package `pkg` for a xacro file's ``$(find pkg)`` (`package_dirs`'s
    first); GraspInputError naming every place searched when there is none."""
    dirs, looked = package_dirs(pkg, urdf_path)
    if dirs:
        return dirs[0]
    raise _no_package(f"{urdf_path}: $(find {pkg}): package '{pkg}'", looked)


def _no_package(what: str, looked: list[str]) -> GraspInputError:
    """The error for a package found nowhere (`what` names it), with every place searched
    (`package_dirs`) and where to put it."""
    return GraspInputError(
        f"{what} not found; searched: {'; '.join(looked)}. Put the package's directory on "
        f"{ROS_PACKAGE_PATH_ENV} or in a model root (GRASP_QUALITY_MODEL_PATH), or source the "
        "ROS install that has it"
    )


#: (element, attribute) -> the numbers it holds (URDF spec; `scale` may be one number for all
#: three axes): checked before yourdfpy, which reports a wrong count as a numpy error
URDF_NUMBERS = {
    ("origin", "xyz"): (3,),
    ("origin", "rpy"): (3,),
    ("axis", "xyz"): (3,),
    ("box", "size"): (3,),
    ("mesh", "scale"): (1, 3),
    ("sphere", "radius"): (1,),
    ("cylinder", "radius"): (1,),
    ("cylinder", "length"): (1,),
    ("limit", "lower"): (1,),
    ("limit", "upper"): (1,),
    ("limit", "effort"): (1,),
    ("limit", "velocity"): (1,),
    ("mimic", "multiplier"): (1,),
    ("mimic", "offset"): (1,),
}


def _check_urdf_text(tree, urdf_path: Path, label: str | None = None) -> None:
    """Refuse, naming the line and element: an unexpanded xacro file (an element of the xacro
    namespace, or a ``${...}`` / ``$(...)`` left in an attribute), and a number attribute of
    URDF_NUMBERS that
    does not hold its count of numbers (NaN and infinity are numbers here: the readers refuse
    them with their element's name)."""
    label = label or str(urdf_path)
    root = tree.getroot()
    for el in root.iter():
        if not isinstance(el.tag, str):
            continue  # comments, processing instructions
        tag = el.tag.rsplit("}", 1)[-1]
        if el.tag.startswith("{") and "xacro" in el.tag.split("}", 1)[0]:
            # an element of the xacro namespace (xacro's output keeps the xmlns:xacro
            # declaration, so the declaration alone says nothing)
            raise GraspInputError(
                f"{label}: line {el.sourceline}: <xacro:{tag}>: a xacro file, not a URDF: name "
                f"it {urdf_path.stem}.urdf.xacro (or set the profile's `urdf:` to the vendor's "
                "top-level .urdf.xacro), with its arguments in the profile's xacro_args, and "
                "it is expanded at load; or expand it first (`xacro <gripper>.urdf.xacro "
                f"[arg:=value ...] > {urdf_path.name}`; its launch files show the arguments)"
            )
        for attr, value in el.attrib.items():
            if "${" in value or "$(" in value:
                raise GraspInputError(
                    f"{label}: line {el.sourceline}: <{tag} {attr}={value!r}> in "
                    f"{_element_owner(el)}: a xacro expression; name the file .urdf.xacro to "
                    "have it expanded at load, or expand it with xacro first"
                )
            counts = URDF_NUMBERS.get((tag, attr))
            if counts is None:
                continue
            words = value.split()
            try:
                [float(w) for w in words]
            except ValueError:
                words = None
            if words is None or len(words) not in counts:
                need = " or ".join(str(c) for c in counts)
                raise GraspInputError(
                    f"{label}: line {el.sourceline}: <{tag} {attr}={value!r}> in "
                    f"{_element_owner(el)}: needs {need} number{'s' if counts[-1] > 1 else ''}"
                )


def _element_owner(el) -> str:
    """'joint NAME' / 'link NAME' of the element's nearest joint or link, else the tag."""
    node = el
    while node is not None:
        tag = node.tag.rsplit("}", 1)[-1] if isinstance(node.tag, str) else ""
        if tag in ("joint", "link") and node.get("name"):
            return f"{tag} '{node.get('name')}'"
        node = node.getparent()
    return f"<{el.tag}>"


def _read_profile(profile_path: Path) -> dict:
    """The grasp profile as a mapping."""
    try:
        prof = load_yaml(profile_path)
    except Exception as e:
        raise GraspInputError(f"{profile_path}: cannot read grasp profile YAML: {e}") from e
    if not isinstance(prof, dict):
        raise GraspInputError(f"{profile_path}: the grasp profile must be a YAML mapping")
    urdf = prof.get("urdf")
    if urdf is not None and not good_urdf_value(urdf):
        raise GraspInputError(
            f"{profile_path}: urdf: {validate.excerpt(urdf)} is not a path relative to the "
            "profile's directory"
        )
    return prof


def _read_joints(robot, ylinks: dict, urdf_path: Path) -> dict[str, Joint]:
    """The URDF's joints: types, links, axes, limits and mimic couplings, checked."""
    joints: dict[str, Joint] = {}
    unlimited: list[str] = []  # mimic joints without lower= and upper=
    for yj in robot.joints:
        where = f"{urdf_path}: joint '{yj.name}'"
        if yj.name in joints:
            raise GraspInputError(f"{where}: defined twice")
        if yj.type not in SUPPORTED_TYPES:
            raise GraspInputError(
                f"{where}: type '{yj.type}' not supported (use one of {', '.join(SUPPORTED_TYPES)})"
            )
        for role, ln in (("parent", yj.parent), ("child", yj.child)):
            if not ln:
                raise GraspInputError(f"{where}: <{role}> has no link")
            if ln not in ylinks:
                raise GraspInputError(f"{where}: {role} link '{ln}' is not a link of the URDF")
        axis = np.asarray(yj.axis if yj.axis is not None else (1.0, 0.0, 0.0), dtype=float)
        if yj.type in MOVABLE_TYPES:
            nrm = float(np.linalg.norm(axis))
            if not nrm > 0 or not math.isfinite(nrm):
                raise GraspInputError(f"{where}: <axis> must be a non-zero vector")
            axis = axis / nrm
        lim = yj.limit
        if (
            yj.type in ("revolute", "prismatic")
            and yj.mimic is not None
            and (lim is None or (lim.lower is None and lim.upper is None))
        ):
            # a follower's limits are its leader's through the coupling (set below)
            lower, upper = -math.inf, math.inf
            unlimited.append(yj.name)
        elif yj.type in ("revolute", "prismatic"):
            if lim is None or lim.upper is None:
                raise GraspInputError(f"{where}: a {yj.type} joint needs <limit lower= upper=>")
            lower = 0.0 if lim.lower is None else float(lim.lower)  # URDF: lower defaults to 0
            upper = float(lim.upper)
            if not (math.isfinite(lower) and math.isfinite(upper)) or lower > upper:
                raise GraspInputError(f"{where}: bad limits lower={lower} upper={upper}")
        elif yj.type == "continuous":
            lower, upper = -math.inf, math.inf
        else:
            lower = upper = 0.0
        mimic = None
        if yj.mimic is not None:
            if yj.type not in MOVABLE_TYPES:
                raise GraspInputError(f"{where}: a {yj.type} joint cannot <mimic>")
            if not yj.mimic.joint:
                raise GraspInputError(f"{where}: <mimic> without joint=")
            mult = 1.0 if yj.mimic.multiplier is None else float(yj.mimic.multiplier)
            off = 0.0 if yj.mimic.offset is None else float(yj.mimic.offset)
            if not (math.isfinite(mult) and math.isfinite(off)):
                raise GraspInputError(
                    f"{where}: <mimic multiplier={mult} offset={off}> must be finite"
                )
            mimic = (str(yj.mimic.joint), mult, off)
        origin = np.eye(4) if yj.origin is None else np.asarray(yj.origin, dtype=float)
        if not np.all(np.isfinite(origin)):
            raise GraspInputError(f"{where}: <origin> has NaN or infinite xyz or rpy")
        origin = origin.copy()
        origin.setflags(write=False)
        axis.setflags(write=False)
        joints[yj.name] = Joint(
            yj.name, yj.type, yj.parent, yj.child, origin, axis, float(lower), float(upper), mimic
        )
    for j in joints.values():
        if j.mimic is not None:
            lead = joints.get(j.mimic[0])
            if lead is None or not lead.movable:
                raise GraspInputError(
                    f"{urdf_path}: joint '{j.name}': <mimic joint="
                    f"'{j.mimic[0]}'> is not a movable joint of the URDF"
                )
            seen, cur = {j.name}, lead
            while cur.mimic is not None:
                if cur.name in seen:
                    raise GraspInputError(f"{urdf_path}: joint '{j.name}': mimic cycle")
                seen.add(cur.name)
                cur = joints[cur.mimic[0]]
    # a follower's limits: the values its coupling gives over its leader's limits, and the
    # declared ones too when it has them (vendor URDFs declare a follower's limits with the
    # coupling's sign flipped or rounded, and closing moves it by the coupling; breakaway, which
    # moves a coupled joint alone, runs to these limits): leaders first (no cycles: see above)
    pending = [n for n, j in joints.items() if j.mimic is not None]
    while pending:
        for name in [n for n in pending if joints[n].mimic[0] not in pending]:
            j = joints[name]
            lead, mult, off = j.mimic
            ends = sorted(mult * v + off for v in (joints[lead].lower, joints[lead].upper))
            finite = all(math.isfinite(e) for e in ends)
            if name in unlimited:
                if not finite:  # a continuous leader
                    raise GraspInputError(
                        f"{urdf_path}: joint '{name}': a {j.type} joint needs <limit lower= "
                        f"upper=> (its leader '{lead}' has no finite limits to follow)"
                    )
                joints[name] = replace(j, lower=float(ends[0]), upper=float(ends[1]))
            elif finite and j.type != "continuous":
                lower, upper = min(j.lower, ends[0]), max(j.upper, ends[1])
                joints[name] = replace(j, lower=float(lower), upper=float(upper))
            pending.remove(name)
    child_of = {}
    for j in joints.values():
        if j.child in child_of:
            raise GraspInputError(
                f"{urdf_path}: link '{j.child}' is the child of two joints "
                f"('{child_of[j.child]}', '{j.name}')"
            )
        child_of[j.child] = j.name
    rooted: set[str] = set()  # links whose walk up ends at a root (no parent joint)
    for start in child_of:  # every link has at most one parent: a loop is a walk up that returns
        walk, on_walk, link = [], set(), start
        while link in child_of and link not in rooted and child_of[link] not in on_walk:
            walk.append(child_of[link])
            on_walk.add(child_of[link])
            link = joints[child_of[link]].parent
        if link in child_of and link not in rooted:
            loop = walk[walk.index(child_of[link]) :]
            raise GraspInputError(
                f"{urdf_path}: the joints {' <- '.join(repr(n) for n in loop)} form a loop "
                "(a URDF is a tree: every link but the root has one parent joint)"
            )
        rooted.update(joints[n].child for n in walk)
    return joints


def _profile_link(
    prof: dict, key: str, ylinks: dict, profile_path: Path, urdf_path: Path, required: bool = True
) -> str | None:
    ln = prof.get(key)
    if ln is None:
        if required:
            raise GraspInputError(f"{profile_path}: missing '{key}'")
        return None
    ln = _profile_name(ln, f"{profile_path}: {key}")
    if ln not in ylinks:
        names = sorted(ylinks)
        shown = ", ".join(names[:12]) + (f", ... ({len(names)})" if len(names) > 12 else "")
        hint = " (a xacro argument such as a prefix may rename them: xacro_args)"
        raise GraspInputError(
            f"{profile_path}: {key} '{ln}' is not a link of {urdf_path}; its links: {shown}"
            + (hint if is_xacro(urdf_path) else "")
        )
    return str(ln)


def _profile_name(value: object, where: str) -> str:
    """A name field of the grasp profile (a link, joint or finger name): a non-empty string."""
    if not isinstance(value, str) or not value:
        raise GraspInputError(f"{where}: {validate.excerpt(value)} is not a name (a string)")
    return value


def _read_links(
    ylinks: dict, prof: dict, known, profile_path: Path, urdf_path: Path
) -> dict[str, Link]:
    """Every link with its collision shapes and its material (the profile's, or its default)."""
    # ---- materials ----
    mats = prof.get("materials") or {}
    if not isinstance(mats, dict):
        raise GraspInputError(f"{profile_path}: 'materials' must be a mapping link -> material")
    default_mat = prof.get("default_material")
    for ln in mats:
        if ln not in ylinks:
            raise GraspInputError(
                f"{profile_path}: materials: link '{ln}' is not a link of {urdf_path}"
            )
    links: dict[str, Link] = {}
    for name, yl in ylinks.items():
        shapes = _link_shapes(yl, urdf_path)
        mat = mats.get(name, default_mat)
        if mat is None:
            if shapes:
                raise GraspInputError(
                    f"{profile_path}: materials: link '{name}' has collision "
                    f"geometry but no material (and no default_material)"
                )
            mat = ""
        else:
            mat = str(mat)
            _check_material(mat, known, f"{profile_path}: materials: link '{name}'")
        links[name] = Link(name, shapes, mat)

    return links


def _read_fingers(
    prof: dict, joints: dict[str, Joint], profile_path: Path, urdf_path: Path
) -> tuple[tuple[Finger, ...], dict[str, Joint]]:
    """The profile's fingers (joint chains, closing joints, breakaway, the links they move) and
    the joints with the fingers' `closes_with` couplings made mimic joints."""
    joints = dict(joints)
    fsrc = prof.get("fingers")
    if not isinstance(fsrc, list) or not fsrc:
        raise GraspInputError(f"{profile_path}: 'fingers' must be a non-empty list")
    fingers = []
    names_seen = set()
    for k, fd in enumerate(fsrc):
        if not isinstance(fd, dict):
            raise GraspInputError(f"{profile_path}: fingers[{k}] must be a mapping")
        fname = _profile_name(fd.get("name", f"finger{k}"), f"{profile_path}: fingers[{k}].name")
        where = f"{profile_path}: finger '{fname}'"
        if fname in names_seen:
            raise GraspInputError(f"{where}: name used twice")
        names_seen.add(fname)
        fj = fd.get("joints")
        if not isinstance(fj, list) or not fj:
            raise GraspInputError(f"{where}: 'joints' must be a non-empty list")
        fj = [_profile_name(x, f"{where}: joints") for x in fj]
        for jn in fj:
            if jn not in joints:
                raise GraspInputError(f"{where}: joint '{jn}' is not a joint of {urdf_path}")
        for a, b in zip(fj, fj[1:]):
            if joints[b].parent not in _subtree(joints, joints[a].child):
                raise GraspInputError(
                    f"{where}: joints '{a}' and '{b}' are not a chain (base to tip) in {urdf_path}"
                )
        cj = fd.get("closing_joint")
        if cj is None:
            raise GraspInputError(f"{where}: missing 'closing_joint'")
        cj = _profile_name(cj, f"{where}: closing_joint")
        if cj not in fj:
            raise GraspInputError(
                f"{where}: closing_joint '{cj}' is not in its joints [{', '.join(fj)}]"
            )
        cjoint = joints[cj]
        if not cjoint.movable or cjoint.mimic is not None:
            raise GraspInputError(
                f"{where}: closing_joint '{cj}' must be a movable, non-mimic joint"
            )
        if not (math.isfinite(cjoint.lower) and math.isfinite(cjoint.upper)):
            raise GraspInputError(f"{where}: closing_joint '{cj}' needs finite limits")
        toward = fd.get("closes_toward", "upper")
        if toward not in CLOSES_TOWARD:
            raise GraspInputError(
                f"{where}: 'closes_toward' must be one of {', '.join(CLOSES_TOWARD)}, "
                f"got {toward!r}"
            )
        closing_open = cjoint.lower if toward == "upper" else cjoint.upper
        joints.update(_closes_with(fd, fj, cj, closing_open, joints, fingers, where))
        breakaway = fd.get("breakaway", False)
        if not isinstance(breakaway, bool):
            raise GraspInputError(f"{where}: 'breakaway' must be true or false")
        # links moved by the closing joint: its subtree plus the subtrees of all its mimic
        # followers, in this finger or another one (a mimic-coupled jaw moves with it)
        moved = list(_subtree(joints, cjoint.child))
        follow = _followers(joints, cj)
        in_chain = [jn for jn in fj if jn in follow]
        for jn in in_chain + [jn for jn in joints if jn in follow and jn not in in_chain]:
            for ln in _subtree(joints, joints[jn].child):
                if ln not in moved:
                    moved.append(ln)
        if breakaway:
            after = fj[fj.index(cj) + 1 :]
            if not any(jn in follow for jn in after):
                raise GraspInputError(
                    f"{where}: breakaway needs a joint after closing_joint '{cj}' that mimics it"
                )
        fingers.append(Finger(fname, tuple(fj), cj, breakaway, tuple(moved), toward))
    closing = [f.closing_joint for f in fingers]
    dup = {c for c in closing if closing.count(c) > 1}
    if dup:
        raise GraspInputError(
            f"{profile_path}: closing joint(s) {', '.join(sorted(dup))} shared by two fingers"
        )
    return tuple(fingers), joints


def _closes_with(
    fd: dict, fj: list[str], cj: str, closing_open: float, joints, fingers, where: str
) -> dict[str, Joint]:
    """A finger's `closes_with` {joint: rate} as mimic joints of its closing joint `cj` (open
    at `closing_open`): value = open + rate * (closing - closing_open), the joint's open value
    0 within its limits (as a settable joint's default)."""
    given = fd.get("closes_with")
    if given is None:
        return {}
    if not isinstance(given, dict) or not given:
        raise GraspInputError(f"{where}: 'closes_with' must be a mapping joint -> rate")
    taken = {f.closing_joint for f in fingers}
    out = {}
    for name, rate in given.items():
        jw = f"{where}: closes_with: joint {validate.excerpt(name)}"
        if name not in fj or name == cj:
            raise GraspInputError(f"{jw} is not one of the finger's other joints")
        j = joints[name]
        if not j.movable or j.mimic is not None or name in taken:
            why = "mimics another in the URDF" if j.mimic is not None else "cannot follow"
            raise GraspInputError(f"{jw}: a {j.type} joint that {why}")
        r = validate.number(rate, f"{jw}: rate")
        if r == 0:
            raise GraspInputError(f"{jw}: rate must not be 0")
        own_open = min(max(0.0, j.lower), j.upper)
        out[name] = replace(j, mimic=(cj, r, own_open - r * closing_open))
    return out


def _read_colors(
    prof: dict,
    joints: dict[str, Joint],
    fingers: tuple[Finger, ...],
    palm: tuple[str, str],
    ylinks: dict,
    profile_path: Path,
) -> dict[str, tuple[float, float, float]]:
    """link -> RGB of every link: the profile's `colors`, else its finger's colour (the finger's
    `color`, default FINGER_PALETTE by finger; links from its first joint out light, those from
    its last joint out dark); PALM_COLOR for the base and palm links; DEFAULT_LINK_COLOR for
    the others."""
    given = prof.get("colors") or {}
    if not isinstance(given, dict):
        raise GraspInputError(f"{profile_path}: 'colors' must be a mapping link -> [r, g, b]")
    colors = {name: DEFAULT_LINK_COLOR for name in ylinks}
    sources = prof["fingers"]  # checked by _read_fingers: a list of mappings, one per finger
    for k, finger in reversed(list(enumerate(fingers))):  # the first finger wins a shared link
        raw = sources[k].get("color")
        base = np.array(
            FINGER_PALETTE[k % len(FINGER_PALETTE)]
            if raw is None
            else validate.rgb(raw, f"{profile_path}: finger '{finger.name}': color")
        )
        tip = set(_subtree(joints, joints[finger.joints[-1]].child))
        for name in _subtree(joints, joints[finger.joints[0]].child):
            shade = base * 0.65 if name in tip else 0.45 + 0.55 * base
            colors[name] = tuple(float(c) for c in shade)
    for name in palm:
        colors[name] = PALM_COLOR
    for name, value in given.items():
        if name not in ylinks:
            raise GraspInputError(f"{profile_path}: colors: '{name}' is not a link of the URDF")
        colors[name] = validate.rgb(value, f"{profile_path}: colors: link '{name}'")
    return colors
