"""Drivers: how FAP frames become UsdSkel animation values for one face.

A driver knows a face's animated blendshape names and joints and turns a
batch of frames into ``blendShapeWeights`` and joint ``rotations`` /
``translations`` (all float32, the types UsdSkel stores), vectorised over
frames. Two drivers exist:

* ``RigDriver`` (``rig.py``): our own spline rig exported as UsdSkel;
* ``MappedDriver`` (here): somebody else's USD face, driven through a
  mapping file (``schemas/mappings/usd_face_example.toml`` documents the
  format) that names their blendshapes and joints.

Both share ``JointChannel``: one FAP moving one joint, linearly, as a rotation
about an axis (radians per FAP unit) or a translation along an axis (scene
units per FAP unit). Rotations are composed in the joint's own rest frame:
``q = q_rest ⊗ q_1 ⊗ q_2 ...`` in the order the channels are listed.
Quaternions are stored x, y, z, w (``GfQuatf`` memory order).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from fapstream.errors import ConfigError, FileFormatError
from fapstream.fap import N_FAPS, fap

__all__ = ["FrameBatch", "JointChannel", "Driver", "MappedDriver", "axis_angle_quat", "quat_mul",
           "load_face_mapping"]


@dataclass
class FrameBatch:
    """Frames as arrays: ``values`` float64 (n, 68) FAP units with undriven = 0,
    ``driven`` bool (n, 68), ``viseme`` int (n, 3) (zeros when not valid)."""

    values: np.ndarray
    driven: np.ndarray
    viseme: np.ndarray

    @classmethod
    def from_frames(cls, frames: Sequence[Any]) -> "FrameBatch":
        n = len(frames)
        raw = np.frombuffer(b"".join(f.fap for f in frames), dtype="<i4").reshape(n, N_FAPS)
        masks = np.frombuffer(b"".join(f.mask for f in frames), dtype=np.uint8).reshape(n, 9)
        driven = np.unpackbits(masks, axis=1, bitorder="little")[:, :N_FAPS].astype(bool)
        vis = np.array([f.viseme for f in frames], dtype=np.int64).reshape(n, 3)
        vis[~driven[:, 0]] = 0
        return cls(np.where(driven, raw.astype(np.float64), 0.0), driven, vis)

    @classmethod
    def rest(cls, n: int = 1) -> "FrameBatch":
        return cls(np.zeros((n, N_FAPS)), np.zeros((n, N_FAPS), bool), np.zeros((n, 3), np.int64))

    def __len__(self) -> int:
        return len(self.values)


def quat_mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton product of x,y,z,w quaternions (broadcasting): apply *b* first, then *a*."""
    ax, ay, az, aw = np.moveaxis(a, -1, 0)
    bx, by, bz, bw = np.moveaxis(b, -1, 0)
    return np.stack([aw * bx + ax * bw + ay * bz - az * by,
                     aw * by - ax * bz + ay * bw + az * bx,
                     aw * bz + ax * by - ay * bx + az * bw,
                     aw * bw - ax * bx - ay * by - az * bz], axis=-1)


def axis_angle_quat(axis: np.ndarray, angle: np.ndarray) -> np.ndarray:
    """x,y,z,w quaternions for rotations by *angle* (radians, shape (n,)) about unit *axis* (3,)."""
    half = 0.5 * np.asarray(angle, dtype=np.float64)[..., None]
    return np.concatenate([np.sin(half) * np.asarray(axis, dtype=np.float64), np.cos(half)], axis=-1)


@dataclass(frozen=True)
class JointChannel:
    """FAP *fap_number* moves joint *joint* (an index into the driver's joints).

    ``kind`` "rotate": angle = value × ``per_unit`` radians about ``axis`` (joint
    rest frame); "translate": offset = value × ``per_unit`` scene units along
    ``axis`` (parent frame).
    """

    joint: int
    fap_number: int
    kind: str
    axis: tuple[float, float, float]
    per_unit: float


@dataclass
class Driver:
    """Blendshape and joint layout of a face plus the frame -> values functions.

    Attributes
    ----------
    blend_shapes : names in ``SkelAnimation.blendShapes`` order.
    joints : joint tokens (paths) the animation lists, in ``SkelAnimation.joints`` order.
    rest_translations, rest_rotations, rest_scales : float32 (J, 3), (J, 4) x,y,z,w, (J, 3).
    channels : the ``JointChannel`` list.
    """

    blend_shapes: tuple[str, ...]
    joints: tuple[str, ...]
    rest_translations: np.ndarray
    rest_rotations: np.ndarray
    rest_scales: np.ndarray
    channels: tuple[JointChannel, ...] = ()

    def weights(self, batch: FrameBatch) -> np.ndarray:  # pragma: no cover - abstract
        raise NotImplementedError

    def joint_values(self, batch: FrameBatch) -> tuple[np.ndarray, np.ndarray]:
        """Rotations float32 (n, J, 4) and translations float32 (n, J, 3) for a batch."""
        n, j = len(batch), len(self.joints)
        rot = np.broadcast_to(self.rest_rotations.astype(np.float64), (n, j, 4)).copy()
        tra = np.broadcast_to(self.rest_translations.astype(np.float64), (n, j, 3)).copy()
        for ch in self.channels:
            v = batch.values[:, ch.fap_number - 1]
            if ch.kind == "rotate":
                rot[:, ch.joint] = quat_mul(rot[:, ch.joint], axis_angle_quat(ch.axis, v * ch.per_unit))
            else:
                tra[:, ch.joint] += v[:, None] * (ch.per_unit * np.asarray(ch.axis))
        return rot.astype(np.float32), tra.astype(np.float32)


# ------------------------------------------------------------------ mapped faces

_AXES = {"x": (1.0, 0.0, 0.0), "y": (0.0, 1.0, 0.0), "z": (0.0, 0.0, 1.0),
         "-x": (-1.0, 0.0, 0.0), "-y": (0.0, -1.0, 0.0), "-z": (0.0, 0.0, -1.0)}
_SOURCES = ("arkit", "vrm", "oculus")


@dataclass(frozen=True)
class _ShapeRule:
    """Weight of one user blendshape: a linear FAP sum, or a vocabulary source."""

    name: str
    gains: np.ndarray | None = None      # (68,): weight = Σ value / full  (1/full per FAP)
    source: tuple[str, str] | None = None  # ("arkit", "jawOpen"), ("vrm", "aa"), ("oculus", "PP")
    clamp: tuple[float, float] | None = (0.0, 1.0)


@dataclass
class FaceMapping:
    """A parsed face-mapping file (see ``load_face_mapping``)."""

    path: str
    skeleton: str | None
    animation: str | None
    shapes: tuple[_ShapeRule, ...]
    joint_specs: dict[str, list[tuple[str, int, tuple[float, float, float], float]]] = field(
        default_factory=dict)

    def blend_shapes_names(self) -> tuple[str, ...]:
        return tuple(r.name for r in self.shapes)


def _axis(value: Any, where: str, path: str) -> tuple[float, float, float]:
    if isinstance(value, str) and value in _AXES:
        return _AXES[value]
    if isinstance(value, list) and len(value) == 3 and all(_number(x) for x in value):
        a = np.asarray(value, dtype=float)
        n = float(np.linalg.norm(a))
        if n > 0:
            return tuple(float(x) for x in a / n)  # type: ignore[return-value]
    raise FileFormatError(f"{where}: axis = {value!r} must be x/y/z/-x/-y/-z or [x, y, z] (nonzero)",
                          path=path)


def _number(x: Any) -> bool:
    """A finite int or float (not a bool, not an int too large for a float)."""
    if isinstance(x, bool) or not isinstance(x, (int, float)):
        return False
    try:
        return math.isfinite(x)
    except OverflowError:
        return False


def _fap_number(key: Any, where: str, path: str) -> int:
    if isinstance(key, bool) or not isinstance(key, (int, str)):
        raise FileFormatError(f"{where}: fap = {key!r} must be a FAP name or number", path=path)
    try:
        digits = isinstance(key, str) and key.isascii() and key.isdigit()
        f = fap(int(key)) if isinstance(key, int) or digits else fap(str(key))
    except KeyError as e:
        raise FileFormatError(f"{where}: {e.args[0]}", path=path) from None
    if f.number <= 2:
        raise FileFormatError(f"{where}: FAP {f.number} ({f.name}) carries no value; use a "
                              "'vrm:' or 'oculus:' source for visemes", path=path)
    return f.number


def load_face_mapping(path: str | Path) -> FaceMapping:
    """Read a face-mapping TOML (``name = "usd-face"``); errors name the file and the key.

    Format (``schemas/mappings/usd_face_example.toml`` is a commented example)::

        format = "fapstream-mapping"
        name = "usd-face"
        version = 1
        skeleton = "/Face/Skel"            # optional: the Skeleton prim (default: the only one)
        [blendshapes]
        JawOpen = "arkit:jawOpen"          # via the ARKit table
        Smile_L = { faps = { raise_l_cornerlip_o = 250 }, clamp = [0, 1] }  # Σ value / full
        V_aa = "vrm:aa"                    # from FAP 1 (viseme) via the VRM table
        [joints.Jaw]                       # joint token as in Skeleton.joints (or its last name)
        rotate = [{ fap = "open_jaw", axis = "x", per_unit = 2e-4 }]         # rad per FAP unit
        translate = [{ fap = "thrust_jaw", axis = "z", per_unit = 0.0015 }]  # scene units per FAP unit
    """
    from fapstream.mappings import ARKIT_SHAPES, VRM_PRESETS, load_table, oculus_to_mpeg4

    t = load_table(path, name="usd-face")
    p = t["_path"]
    for key in ("skeleton", "animation"):
        if t.get(key) is not None and not isinstance(t[key], str):
            raise FileFormatError(f"{key} = {t[key]!r} must be a prim path string", path=p)
    for key in ("blendshapes", "joints"):
        if not isinstance(t.get(key) or {}, Mapping):
            raise FileFormatError(f"{key}: expected a table, got {t[key]!r}", path=p)
    shapes = []
    for name, rule in (t.get("blendshapes") or {}).items():
        where = f"blendshapes.{name}"
        if isinstance(rule, str):
            src, _, key = rule.partition(":")
            if src not in _SOURCES:
                raise FileFormatError(f"{where}: source {rule!r} must be one of "
                                      f"{', '.join(s + ':NAME' for s in _SOURCES)}", path=p)
            ok = (key in ARKIT_SHAPES if src == "arkit" else key in VRM_PRESETS if src == "vrm"
                  else _is_oculus(key, oculus_to_mpeg4))
            if not ok:
                raise FileFormatError(f"{where}: {key!r} is not a {src} name", path=p)
            shapes.append(_ShapeRule(name, source=(src, key)))
            continue
        if not isinstance(rule, Mapping) or not isinstance(rule.get("faps"), Mapping) or not rule["faps"]:
            raise FileFormatError(f"{where}: expected 'source:NAME' or {{ faps = {{ fap = full }} }}",
                                  path=p)
        gains = np.zeros(N_FAPS)
        for k, full in rule["faps"].items():
            n = _fap_number(k, f"{where}.faps", p)
            if not _number(full) or full == 0:
                raise FileFormatError(f"{where}.faps.{k}: full = {full!r} must be a nonzero number "
                                      "(FAP units at weight 1)", path=p)
            gains[n - 1] = 1.0 / float(full)
        clamp = rule.get("clamp", [0.0, 1.0])
        if clamp is not False:
            if not (isinstance(clamp, list) and len(clamp) == 2 and all(_number(x) for x in clamp)
                    and clamp[0] < clamp[1]):
                raise FileFormatError(f"{where}.clamp: {clamp!r} must be [lo, hi] with lo < hi, "
                                      "or false", path=p)
            clamp = (float(clamp[0]), float(clamp[1]))
        shapes.append(_ShapeRule(name, gains=gains, clamp=clamp or None))
    joints: dict[str, list] = {}
    for jname, spec in (t.get("joints") or {}).items():
        chans = []
        if not isinstance(spec, Mapping):
            raise FileFormatError(f"joints.{jname}: expected a table, got {spec!r}", path=p)
        for kind in ("rotate", "translate"):
            if not isinstance(spec.get(kind, []), list):
                raise FileFormatError(f"joints.{jname}.{kind}: expected a list of "
                                      "{ fap, axis, per_unit } tables", path=p)
            for i, ch in enumerate(spec.get(kind, [])):
                where = f"joints.{jname}.{kind}[{i}]"
                if not isinstance(ch, Mapping) or "fap" not in ch or "per_unit" not in ch:
                    raise FileFormatError(f"{where}: needs fap, axis and per_unit", path=p)
                per = ch["per_unit"]
                if not _number(per):
                    raise FileFormatError(f"{where}: per_unit = {per!r} is not a number", path=p)
                chans.append((kind, _fap_number(ch["fap"], where, p),
                              _axis(ch.get("axis"), where, p), float(per)))
        unknown = set(spec) - {"rotate", "translate"}
        if unknown:
            raise FileFormatError(f"joints.{jname}: unknown keys {sorted(unknown)} "
                                  "(rotate, translate)", path=p)
        joints[jname] = chans
    if not shapes and not joints:
        raise FileFormatError("maps no blendshapes and no joints", path=p)
    return FaceMapping(p, t.get("skeleton"), t.get("animation"), tuple(shapes), joints)


def _is_oculus(name: str, lookup) -> bool:
    try:
        lookup(name)
        return True
    except ValueError:
        return False


class MappedDriver(Driver):
    """Drive a user's UsdSkel face through a ``FaceMapping``.

    Parameters
    ----------
    mapping : the parsed mapping.
    skel_joints : the Skeleton's ``joints`` tokens.
    rest : (translations (J,3), rotations (J,4) x,y,z,w, scales (J,3)) of the
        Skeleton's rest pose, for the joints the mapping animates.
    """

    def __init__(self, mapping: FaceMapping, skel_joints: Sequence[str],
                 rest: Mapping[str, tuple[np.ndarray, np.ndarray, np.ndarray]]) -> None:
        names = []
        for jname in mapping.joint_specs:
            hits = [j for j in skel_joints if j == jname or j.rsplit("/", 1)[-1] == jname]
            if len(hits) != 1:
                raise ConfigError(f"{mapping.path}: joints.{jname}: "
                                  + ("no such joint" if not hits else f"ambiguous: {hits}")
                                  + f" in the skeleton (joints: {', '.join(skel_joints)})")
            names.append(hits[0])
        channels = []
        for ji, jname in enumerate(mapping.joint_specs):
            for kind, n, axis, per in mapping.joint_specs[jname]:
                channels.append(JointChannel(ji, n, kind, axis, per))
        tr = np.array([rest[j][0] for j in names], np.float32).reshape(-1, 3)
        ro = np.array([rest[j][1] for j in names], np.float32).reshape(-1, 4)
        sc = np.array([rest[j][2] for j in names], np.float32).reshape(-1, 3)
        super().__init__(tuple(r.name for r in mapping.shapes), tuple(names), tr, ro, sc,
                         tuple(channels))
        self.mapping = mapping
        rules = mapping.shapes
        self._linear = [i for i, r in enumerate(rules) if r.gains is not None]
        self._G = np.stack([rules[i].gains for i in self._linear], axis=1) if self._linear else None
        self._sources = [(i, r.source) for i, r in enumerate(rules) if r.source is not None]

    def weights(self, batch: FrameBatch) -> np.ndarray:
        from fapstream.mappings import ARKIT_SHAPES, arkit_map, mpeg4_to_vrm, oculus_to_mpeg4

        n = len(batch)
        out = np.zeros((n, len(self.blend_shapes)))
        if self._G is not None:
            lin = batch.values @ self._G
            for k, i in enumerate(self._linear):
                c = self.mapping.shapes[i].clamp
                out[:, i] = np.clip(lin[:, k], *c) if c else lin[:, k]
        if any(s[0] == "arkit" for _, s in self._sources):
            ark = arkit_map().from_fap(batch.values, batch.driven)
            ark = ark.reshape(n, len(ARKIT_SHAPES))
            idx = {s: k for k, s in enumerate(ARKIT_SHAPES)}
        for i, (src, key) in self._sources:
            if src == "arkit":
                out[:, i] = ark[:, idx[key]]
            elif src == "vrm":  # shape = blend/63 · V(s1) + (1 - blend/63) · V(s2)
                table = np.array([mpeg4_to_vrm(v).get(key, 0.0) for v in range(15)])
                s1, s2, b = batch.viseme.T
                a = b / 63.0
                out[:, i] = np.where(batch.driven[:, 0], a * table[s1] + (1 - a) * table[s2], 0.0)
            else:
                target = oculus_to_mpeg4(key)
                s1, s2, b = batch.viseme.T
                a = b / 63.0
                out[:, i] = np.where(batch.driven[:, 0],
                                     a * (s1 == target) + (1 - a) * (s2 == target), 0.0)
        return out.astype(np.float32)
