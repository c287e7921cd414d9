"""Our spline-rig face as UsdSkel: ``RigFace`` and its ``RigDriver``.

Layout of the exported asset::

    /Face                 SkelRoot (defaultPrim)
      Skel                Skeleton: root, root/head, root/head/jaw,
                          root/head/jaw/tongue, root/head/eye_l, root/head/eye_r
      FapAnimation        SkelAnimation (blendShapeWeights, rotations, translations)
      Geom/<mesh>         Mesh + UsdSkelBindingAPI, BlendShape children fapNN_<name>

**Blendshapes per driven low-level FAP, not per articulatory parameter**, for
three reasons: (1) the rig's non-rigid part is *linear* in the FAP values
(``V + W · B · G · fap``, DESIGN §8.3-4), so one blendshape per FAP at a
reference amplitude reproduces it exactly at every value, and both signs
(weights may be negative); (2) FAP streams from elsewhere (Greta, Xface, a
``.fap`` file) drive FAPs our articulatory space never touches (brows,
cheeks, eyelids), which per-parameter shapes could not show; (3) the weight
of each shape is then a plain function of one wire value, which other tools
can read without our gain table. The offsets are the rig's own linear term
(``binding.W[mesh] @ binding.B @ rig.point_displacements(e_n)``).

**Joints for the rigid motions**, exactly as the rig does them: FAP 3
(open_jaw) is a rotation about the jaw pivot whose angle is solved so FP 2.1
drops by v × MNS, with the condyle slide that keeps 2.1 moving straight down
(the rig's ``jaw_transform``, vectorised here and checked against it), 14/15
translate the jaw; 23-26 rotate the eyeballs (yaw then pitch, 1e-5 rad per AU) and 27/28
push them forward; 48-50 rotate the head about its pivot (yaw, pitch, roll).
The lower teeth follow the jaw rigidly, the tongue joint hangs under the jaw,
and the skin is linear-blend skinned between head and jaw with the rig's own
per-vertex jaw weights, which is the rig's ``V + jw · (J(V) - V)``.
UsdSkel applies blendshapes before skinning, in the rig's order too.

Not reproduced: the rig's eyelid "slide over the eyeball" correction (a
nonlinear push of lid vertices), which only matters for eyelid FAPs large
enough to sink the lid into the eye.
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np

from fapstream.fap import AU_RAD, FAPS, N_FAPS

from ._pxr import pxr
from .drivers import Driver, FrameBatch, JointChannel, axis_angle_quat, quat_mul
from .writer import ANIMATION_NAME, define_animation

__all__ = ["RigFace", "RigDriver", "JOINTS", "REFERENCE_UNITS", "blend_shape_name"]

# Joint paths (UsdSkel tokens, parent before child).
JOINTS = ("root", "root/head", "root/head/jaw", "root/head/jaw/tongue",
          "root/head/eye_l", "root/head/eye_r")
HEAD, JAW, TONGUE, EYE_L, EYE_R = 1, 2, 3, 4, 5

# FAP value at blendshape weight 1.0, per unit. 512 FAPU is half a reference
# distance (half the mouth-nose separation for MNS), so speech stays within
# about -1..1; angular FAPs (only 47, tongue_roll, is a shape) use 1e5 AU = 1 rad.
REFERENCE_UNITS = {"MNS": 512.0, "MW": 512.0, "ENS": 512.0, "ES": 512.0, "IRISD": 512.0,
                   "AU": 100_000.0}

# FAPs moved by joints, not shapes (the rig's JAW_FAPS, eye and head FAPs).
JOINT_FAPS = frozenset((3, 14, 15, 23, 24, 25, 26, 27, 28, 48, 49, 50))
# Pupil dilation (29/30) has no geometry in the rig: no shape, no joint.
NO_GEOMETRY = frozenset((29, 30))


def blend_shape_name(number: int) -> str:
    """``fap04_lower_t_midlip`` for FAP 4: the blendshape token of a FAP."""
    return f"fap{number:02d}_{FAPS[number - 1].name}"


@dataclass
class _MeshPlan:
    name: str
    points: np.ndarray          # (n, 3) float32 rest
    faces: np.ndarray           # (m, 3) int
    joints: tuple[int, ...]     # joint indices influencing it
    weights: np.ndarray | None  # (n,) jaw weight for skin LBS (head 1-w, jaw w); None = rigid
    shapes: list[tuple[str, np.ndarray, np.ndarray]]  # (token, point indices, offsets)
    color: tuple[float, float, float] | None


class RigFace:
    """A spline-rig ``Face`` prepared for UsdSkel (offsets computed once).

    Parameters
    ----------
    rig : a ``fapstream.renderers.spline_rig.Rig``.

    Attributes
    ----------
    shape_faps : FAP numbers that have a blendshape, ascending.
    """

    def __init__(self, rig: Any) -> None:
        self.rig = rig
        face = rig.face
        self.face = face
        disabled = set(getattr(face, "disabled_faps", ()))
        self.disabled = np.zeros(N_FAPS, bool)
        for n in disabled:
            self.disabled[n - 1] = True
        jaw = face.jaw
        self.jaw_pivot = np.asarray(jaw["pivot"], float)
        self.jaw_axis = np.asarray(jaw["axis"], float)
        self.chin = np.asarray(face.feature_points["2.1"], float)
        self.head_pivot = np.asarray(face.head_pivot, float)
        self.eyes = {side: (e["mesh"], np.asarray(e["center"], float)) for side, e in face.eyes.items()}
        rigid = set(jaw["rigid"])
        skin = jaw["skin"]
        eye_mesh = {m: (EYE_L if side == "left" else EYE_R) for side, (m, _) in self.eyes.items()}
        b = rig.binding
        self.reference = np.array([REFERENCE_UNITS.get(f.unit, 512.0) for f in FAPS])
        candidates = [f.number for f in FAPS[2:] if f.number not in JOINT_FAPS
                      and f.number not in NO_GEOMETRY and not self.disabled[f.index]]
        offsets: dict[str, dict[int, np.ndarray]] = {m: {} for m in face.meshes}
        for n in candidates:
            e = np.zeros(N_FAPS)
            e[n - 1] = self.reference[n - 1]
            dS = b.B @ rig.point_displacements(e)
            for m, W in b.W.items():
                if W.nnz:
                    off = np.asarray(W @ dS, np.float32)
                    if np.any(off):
                        offsets[m][n] = off
        self.shape_faps = tuple(sorted({n for per in offsets.values() for n in per}))
        self.meshes: list[_MeshPlan] = []
        for m, (V, F) in face.meshes.items():
            if m == skin:
                joints, w = (HEAD, JAW), np.asarray(b.jaw_weight, np.float32)
            elif m in rigid:
                is_tongue = getattr(face, "roles", {}).get(m) == "tongue" or "tongue" in m
                joints, w = ((TONGUE,) if is_tongue else (JAW,)), None
            elif m in eye_mesh:
                joints, w = (eye_mesh[m],), None
            else:
                joints, w = (HEAD,), None
            shapes = []
            for n, off in sorted(offsets[m].items()):
                idx = np.flatnonzero(np.any(off != 0, axis=1))
                shapes.append((blend_shape_name(n), idx.astype(np.int32), off[idx]))
            self.meshes.append(_MeshPlan(m, np.asarray(V, np.float32), np.asarray(F, np.int64),
                                         joints, w, shapes, _mesh_color(face, m)))
        self.joint_world = self._joint_positions()
        self._jaw_vectorised = self._check_jaw()

    @classmethod
    def from_path(cls, path: str | Path | None = None) -> "RigFace":
        """The default face (None) or a face folder; the default one is built once per process."""
        if path is None:
            return _default_rig_face()
        from fapstream.renderers.spline_rig import Rig, load_face

        return cls(Rig(load_face(path)))

    def __repr__(self) -> str:
        return (f"RigFace({self.face.name!r}, meshes={len(self.meshes)}, "
                f"blendshapes={len(self.shape_faps)})")

    def _joint_positions(self) -> np.ndarray:
        tongue = next((p.points.mean(axis=0) for p in self.meshes if TONGUE in p.joints), self.jaw_pivot)
        pos = np.zeros((len(JOINTS), 3))
        pos[HEAD] = self.head_pivot
        pos[JAW] = self.jaw_pivot
        pos[TONGUE] = tongue
        for side, (_, c) in self.eyes.items():
            pos[EYE_L if side == "left" else EYE_R] = c
        return pos

    # -------------------------------------------------------------- driver
    def driver(self) -> "RigDriver":
        parent = [-1, 0, HEAD, JAW, HEAD, HEAD]
        world = self.joint_world
        local = np.array([world[j] - (world[parent[j]] if parent[j] >= 0 else 0.0)
                          for j in range(len(JOINTS))], np.float32)
        fapu = self.face.fapu
        ch = [JointChannel(HEAD, 49, "rotate", (0.0, 1.0, 0.0), AU_RAD),   # yaw + = left
              JointChannel(HEAD, 48, "rotate", (1.0, 0.0, 0.0), AU_RAD),   # pitch + = down
              JointChannel(HEAD, 50, "rotate", (0.0, 0.0, 1.0), AU_RAD)]   # roll + = right
        # the jaw (3 open, 14 thrust, 15 shift) is RigFace.jaw_pose, not linear channels
        for side, j in (("left", EYE_L), ("right", EYE_R)):
            if side not in self.eyes:
                continue
            yaw, pitch, thrust = (23, 25, 27) if side == "left" else (24, 26, 28)
            ch += [JointChannel(j, yaw, "rotate", (0.0, 1.0, 0.0), AU_RAD),
                   JointChannel(j, pitch, "rotate", (1.0, 0.0, 0.0), AU_RAD),
                   JointChannel(j, thrust, "translate", (0.0, 0.0, 1.0), fapu["ES"])]
        ch = [c for c in ch if not self.disabled[c.fap_number - 1]]
        rot = np.tile(np.array([0, 0, 0, 1], np.float32), (len(JOINTS), 1))
        return RigDriver(tuple(blend_shape_name(n) for n in self.shape_faps), JOINTS, local, rot,
                         np.ones((len(JOINTS), 3), np.float32), tuple(ch), face=self)

    def jaw_angle(self, open_jaw: np.ndarray) -> np.ndarray:
        """Jaw rotation (radians about the jaw axis) that drops FP 2.1 by v × MNS,
        vectorised over frames: the rig's Newton solve (``Rig.jaw_transform``)."""
        d = np.asarray(open_jaw, float) * self.face.fapu["MNS"]
        if self.disabled[2]:
            return np.zeros_like(d)
        a = self.jaw_axis / np.linalg.norm(self.jaw_axis)
        r = self.chin - self.jaw_pivot
        ar = np.cross(a, r)
        lever = ar[1]
        th = -d / lever if abs(lever) > 1e-12 else np.zeros_like(d)
        for _ in range(6):  # Rodrigues, y component: (R r)_y and its derivative
            c, s = np.cos(th), np.sin(th)
            ry = r[1] * c + ar[1] * s + a[1] * (a @ r) * (1 - c)
            dR = -r[1] * s + ar[1] * c + a[1] * (a @ r) * s
            safe = np.abs(dR) >= 1e-15
            th = np.where(safe, th - (ry - r[1] + d) / np.where(safe, dR, 1.0), th)
        return np.where(d == 0.0, 0.0, th)

    def jaw_pose(self, values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Jaw rotation quaternions (n, 4) x,y,z,w and translations (n, 3) for FAP
        rows (n, 68): the rig's ``jaw_transform``, vectorised.

        Besides the hinge angle, the rig slides the condyles forward so FP 2.1
        drops straight down (t_z = -((R r) - r)_z). ``_check_jaw`` compares this
        with ``Rig.jaw_transform`` once; if the rig's jaw model ever differs,
        each frame is asked of the rig instead.
        """
        v = np.asarray(values, float)
        fapu = self.face.fapu
        if not self._jaw_vectorised:
            qs, ts = [], []
            for row in v:
                R, t = self.rig.jaw_transform(row)
                qs.append(_mat_to_quat(R))
                ts.append(t)
            return np.array(qs).reshape(-1, 4), np.array(ts).reshape(-1, 3)
        a = self.jaw_axis / np.linalg.norm(self.jaw_axis)
        th = self.jaw_angle(v[:, 2])
        r = self.chin - self.jaw_pivot
        c, s = np.cos(th)[:, None], np.sin(th)[:, None]
        rr = r * c + np.cross(a, r) * s + a * (a @ r) * (1 - c)   # R r, per frame
        t = np.stack([-v[:, 14] * fapu["MW"], np.zeros(len(v)), v[:, 13] * fapu["MNS"]], axis=1)
        t[:, 2] -= rr[:, 2] - r[2]
        return axis_angle_quat(a, th), t

    def _check_jaw(self) -> bool:
        probe = np.zeros((4, N_FAPS))
        probe[:, 2] = (1.0, 137.0, 512.0, 900.0)
        probe[:, 13] = (0.0, 50.0, -20.0, 100.0)
        probe[:, 14] = (0.0, -40.0, 60.0, 0.0)
        self._jaw_vectorised = True
        q, t = self.jaw_pose(probe)
        for i, row in enumerate(probe):
            R, t_rig = self.rig.jaw_transform(row)
            if not (np.allclose(_quat_to_mat(q[i]), R, atol=1e-12) and np.allclose(t[i], t_rig, atol=1e-12)):
                return False
        return True

    def meters_per_unit(self) -> float:
        """From the face folder's manifest ``units`` (m, cm, mm); the default face is in metres."""
        units = "m"
        where = getattr(self.face, "path", None)
        manifest = None if where is None else (Path(where) if Path(where).is_file()
                                               else Path(where) / "face.json")
        if manifest is not None and manifest.is_file():
            import json

            units = json.loads(manifest.read_text(encoding="utf-8")).get("units", "m")
        return {"m": 1.0, "cm": 0.01, "mm": 0.001}.get(units, 1.0)

    # -------------------------------------------------------------- authoring
    def author(self, stage: Any, out_path: Path) -> tuple[Driver, Any]:
        p = pxr()
        Sdf, UsdGeom, UsdSkel, Vt, Gf = p.Sdf, p.UsdGeom, p.UsdSkel, p.Vt, p.Gf
        UsdGeom.SetStageUpAxis(stage, UsdGeom.Tokens.y)
        UsdGeom.SetStageMetersPerUnit(stage, self.meters_per_unit())
        root = UsdSkel.Root.Define(stage, "/Face")
        stage.SetDefaultPrim(root.GetPrim())
        skel = UsdSkel.Skeleton.Define(stage, "/Face/Skel")
        skel.CreateJointsAttr(Vt.TokenArray(list(JOINTS)))
        driver = self.driver()
        world = [Gf.Matrix4d().SetTranslate(Gf.Vec3d(*map(float, w))) for w in self.joint_world]
        local = [Gf.Matrix4d().SetTranslate(Gf.Vec3d(*map(float, t))) for t in driver.rest_translations]
        skel.CreateBindTransformsAttr(Vt.Matrix4dArray(world))
        skel.CreateRestTransformsAttr(Vt.Matrix4dArray(local))
        anim_path = Sdf.Path("/Face").AppendChild(ANIMATION_NAME)
        define_animation(stage, anim_path, driver)
        UsdSkel.BindingAPI.Apply(skel.GetPrim()).CreateAnimationSourceRel().SetTargets([anim_path])
        UsdGeom.Scope.Define(stage, "/Face/Geom")
        for plan in self.meshes:
            mesh = UsdGeom.Mesh.Define(stage, f"/Face/Geom/{plan.name}")
            mesh.CreatePointsAttr(Vt.Vec3fArray.FromNumpy(plan.points))
            mesh.CreateFaceVertexCountsAttr(Vt.IntArray.FromNumpy(
                np.full(len(plan.faces), 3, np.int32)))
            mesh.CreateFaceVertexIndicesAttr(Vt.IntArray.FromNumpy(
                plan.faces.reshape(-1).astype(np.int32)))
            mesh.CreateSubdivisionSchemeAttr(UsdGeom.Tokens.none)
            lo, hi = plan.points.min(axis=0), plan.points.max(axis=0)
            mesh.CreateExtentAttr(Vt.Vec3fArray([Gf.Vec3f(*map(float, lo)), Gf.Vec3f(*map(float, hi))]))
            vcol = getattr(self.face, "colors", {}).get(plan.name)
            if vcol is not None and len(vcol) == len(plan.points):  # lips, brows: per vertex
                pv = UsdGeom.PrimvarsAPI(mesh).CreatePrimvar(
                    "displayColor", Sdf.ValueTypeNames.Color3fArray, UsdGeom.Tokens.vertex)
                pv.Set(Vt.Vec3fArray.FromNumpy(np.ascontiguousarray(np.asarray(vcol)[:, :3], np.float32)))
            elif plan.color is not None:
                mesh.CreateDisplayColorAttr(Vt.Vec3fArray([Gf.Vec3f(*plan.color)]))
            bind = UsdSkel.BindingAPI.Apply(mesh.GetPrim())
            bind.CreateSkeletonRel().SetTargets([skel.GetPath()])
            bind.CreateGeomBindTransformAttr(Gf.Matrix4d(1))
            if plan.weights is None:
                bind.CreateJointIndicesPrimvar(True, 1).Set(Vt.IntArray([plan.joints[0]]))
                bind.CreateJointWeightsPrimvar(True, 1).Set(Vt.FloatArray([1.0]))
            else:
                n = len(plan.points)
                idx = np.tile(np.array(plan.joints, np.int32), n)
                w = np.stack([1.0 - plan.weights, plan.weights], axis=1).astype(np.float32).reshape(-1)
                bind.CreateJointIndicesPrimvar(False, 2).Set(Vt.IntArray.FromNumpy(idx))
                bind.CreateJointWeightsPrimvar(False, 2).Set(Vt.FloatArray.FromNumpy(w))
            if plan.shapes:
                targets = []
                for token, pidx, off in plan.shapes:
                    bs = UsdSkel.BlendShape.Define(stage, mesh.GetPath().AppendChild(token))
                    bs.CreateOffsetsAttr(Vt.Vec3fArray.FromNumpy(np.ascontiguousarray(off)))
                    bs.CreatePointIndicesAttr(Vt.IntArray.FromNumpy(pidx))
                    targets.append(bs.GetPath())
                bind.CreateBlendShapesAttr(Vt.TokenArray([t for t, _, _ in plan.shapes]))
                bind.CreateBlendShapeTargetsRel().SetTargets(targets)
        return driver, anim_path


def _mesh_color(face: Any, mesh: str) -> tuple[float, float, float] | None:
    try:
        mat = face.materials[face.mesh_material[mesh]]
        return tuple(float(x) for x in mat.color[:3])  # type: ignore[return-value]
    except (AttributeError, KeyError, TypeError):
        return None


class RigDriver(Driver):
    """``Driver`` of a ``RigFace``: weight = FAP value / reference, jaw from the rig's solve."""

    def __init__(self, *args: Any, face: RigFace) -> None:
        super().__init__(*args)
        self.face = face
        self._cols = np.array(face.shape_faps, int) - 1
        self._ref = face.reference[self._cols]

    def weights(self, batch: FrameBatch) -> np.ndarray:
        v = np.where(self.face.disabled, 0.0, batch.values)
        return (v[:, self._cols] / self._ref).astype(np.float32)

    def joint_values(self, batch: FrameBatch) -> tuple[np.ndarray, np.ndarray]:
        v = np.where(self.face.disabled, 0.0, batch.values)
        rot, tra = super().joint_values(FrameBatch(v, batch.driven, batch.viseme))
        q, t = self.face.jaw_pose(v)
        rot[:, JAW] = quat_mul(rot[:, JAW].astype(np.float64), q).astype(np.float32)
        tra[:, JAW] = (tra[:, JAW].astype(np.float64) + t).astype(np.float32)
        return rot, tra


def _quat_to_mat(q: np.ndarray) -> np.ndarray:
    x, y, z, w = q
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def _mat_to_quat(R: np.ndarray) -> np.ndarray:
    """x,y,z,w of a rotation matrix (column-vector convention), Shepperd's method."""
    R = np.asarray(R, float)
    tr = np.trace(R)
    if tr > 0:
        s = 2.0 * np.sqrt(tr + 1.0)
        return np.array([(R[2, 1] - R[1, 2]) / s, (R[0, 2] - R[2, 0]) / s, (R[1, 0] - R[0, 1]) / s, s / 4])
    i = int(np.argmax(np.diag(R)))
    j, k = (i + 1) % 3, (i + 2) % 3
    s = 2.0 * np.sqrt(1.0 + R[i, i] - R[j, j] - R[k, k])
    q = np.zeros(4)
    q[i] = s / 4
    q[j] = (R[j, i] + R[i, j]) / s
    q[k] = (R[k, i] + R[i, k]) / s
    q[3] = (R[k, j] - R[j, k]) / s
    return q


@lru_cache(maxsize=1)
def _default_rig_face() -> RigFace:
    from fapstream.renderers.spline_rig import Rig

    return RigFace(Rig(None))
