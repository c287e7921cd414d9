"""ICT-FaceKit as a fapstream face: import, feature points, expression shapes.

The ICT Face Model Light (USC ICT Vision and Graphics Lab, MIT licence) is one
realistic head registered from light-stage scans: 26,719 vertices in 17 parts
(face, head and neck, mouth socket, eye sockets, gums and tongue, teeth,
eyeballs, lacrimal fluid, eye blend and occlusion meshes, eyelashes), 55
expression shapes with ARKit names (``_L``/``_R`` for the face's own left and
right) and the 68 Multi-PIE landmark vertices.

``import_ict(src, dest)`` converts a copy of the model's folder (``.obj`` or
``.obj.gz`` files plus ``vertex_indices.json``) into a face folder
(docs/faces.md §1): binary PLY meshes with float32 vertices in metres, the
MPEG-4 feature points located from the landmarks, the part ranges and the
mesh topology, the curve table of DESIGN §8.5 with radii scaled to this head,
the jaw pivot fitted to the model's own ``jawOpen`` shape, and
``expressions.npz``: each shape's non-zero vertex deltas (sparse, float32).

``load_expressions(face)`` reads them back as ``Expressions``:
``expr.pose(weights) -> {mesh: vertices}`` drives the same meshes with the
ICT shapes (the ARKit path, ``fapstream.renderers.spline_rig.arkit_face``).

A converted copy ships in ``data/ict_face`` with the MIT notice (``--face ict``).
Parts dropped on import: lacrimal fluid, eye blend and eye occlusion meshes
(transparent helper geometry for Unreal's eye shaders; drawn opaque they cover
the eyes). Everything else is kept.
"""
from __future__ import annotations

import gzip
import json
import shutil
import zlib
from dataclasses import dataclass
from pathlib import Path
from typing import Mapping

import numpy as np

from fapstream.errors import FileFormatError

__all__ = ["import_ict", "read_obj", "load_expressions", "Expressions", "ICT_DIR", "PARTS",
           "ICT_SHAPES", "find_source"]

ICT_DIR = Path(__file__).resolve().parent / "data" / "ict_face"
CM = 0.01   # the model is in centimetres (nose to chin ~7 cm, eye separation 6.2 cm)

# Vertex ranges of the parts (README.md of the model, "Face Model Topology"), inclusive.
PARTS: Mapping[str, tuple[int, int]] = {
    "face": (0, 9408), "head_neck": (9409, 11247), "mouth_socket": (11248, 13293),
    "eye_socket_l": (13294, 13677), "eye_socket_r": (13678, 14061),
    "gums_tongue": (14062, 17038), "teeth": (17039, 21450),
    "eyeball_l": (21451, 23020), "eyeball_r": (23021, 24590),
    "lacrimal_l": (24591, 24794), "lacrimal_r": (24795, 24998),
    "eye_blend_l": (24999, 25022), "eye_blend_r": (25023, 25046),
    "eye_occlusion_l": (25047, 25198), "eye_occlusion_r": (25199, 25350),
    "eyelashes_l": (25351, 26034), "eyelashes_r": (26035, 26718),
}
UPPER_TEETH = (17039, 19246)   # teeth #0-#15 (README "Teeth Details")
LOWER_TEETH = (19247, 21450)   # teeth #16-#31
IRIS = {"l": (22221, 23020), "r": (23791, 24590)}   # "Eyeball Details"
# Left = the face's own left (+x): the model's landmark 0 (Multi-PIE right jaw) has x < 0.

# The 55 expression shapes of the light model (53 + pupil dilation).
ICT_SHAPES = (
    "browDown_L", "browDown_R", "browInnerUp_L", "browInnerUp_R", "browOuterUp_L", "browOuterUp_R",
    "cheekPuff_L", "cheekPuff_R", "cheekSquint_L", "cheekSquint_R", "eyeBlink_L", "eyeBlink_R",
    "eyeLookDown_L", "eyeLookDown_R", "eyeLookIn_L", "eyeLookIn_R", "eyeLookOut_L", "eyeLookOut_R",
    "eyeLookUp_L", "eyeLookUp_R", "eyeSquint_L", "eyeSquint_R", "eyeWide_L", "eyeWide_R",
    "jawForward", "jawLeft", "jawOpen", "jawRight", "mouthClose", "mouthDimple_L", "mouthDimple_R",
    "mouthFrown_L", "mouthFrown_R", "mouthFunnel", "mouthLeft", "mouthLowerDown_L",
    "mouthLowerDown_R", "mouthPress_L", "mouthPress_R", "mouthPucker", "mouthRight",
    "mouthRollLower", "mouthRollUpper", "mouthShrugLower", "mouthShrugUpper", "mouthSmile_L",
    "mouthSmile_R", "mouthStretch_L", "mouthStretch_R", "mouthUpperUp_L", "mouthUpperUp_R",
    "noseSneer_L", "noseSneer_R", "PupilDilate_L", "PupilDilate_R",
)
NEUTRAL = "generic_neutral_mesh"
DELTA_EPS_M = 1e-6   # deltas below 1 micrometre are dropped from the sparse shapes

# Vertex colours (linear RGB, multiplied after lighting): why these: a light skin
# tone, lips and gums redder and darker, the mouth socket dark so an open mouth
# reads as a cavity, teeth off-white.
_SKIN = (0.86, 0.66, 0.55)
_LIP = (0.70, 0.36, 0.36)
_SOCKET = (0.16, 0.04, 0.04)
_GUM = (0.72, 0.34, 0.36)
_TONGUE = (0.74, 0.36, 0.36)
_TEETH = (0.92, 0.90, 0.84)
_SCLERA = (0.93, 0.92, 0.90)
_IRIS = (0.30, 0.20, 0.11)
_PUPIL = (0.02, 0.02, 0.02)
_LASH = (0.10, 0.07, 0.06)
_BROW = (0.34, 0.23, 0.17)
_HAIR = (0.22, 0.14, 0.09)


# ---------------------------------------------------------------- OBJ reading

def _open_text(path: Path) -> str:
    try:
        if path.suffix == ".gz":
            with gzip.open(path, "rt", encoding="utf-8", errors="replace") as fh:
                return fh.read()
        return path.read_text(encoding="utf-8", errors="replace")
    except (OSError, EOFError, zlib.error) as e:   # gzip.BadGzipFile is an OSError
        raise FileFormatError(f"cannot read: {e}", path=str(path)) from e


def read_obj(path: str | Path, *, faces: bool = True) -> tuple[np.ndarray, list[list[int]] | None]:
    """Vertices (n, 3) float64 and polygons (0-based vertex indices) of a Wavefront OBJ file.

    Raises ``FileFormatError`` naming the file and line of a malformed ``v`` or ``f`` record.
    """
    path = Path(path)
    text = _open_text(path)
    vs: list[str] = []
    polys: list[list[int]] = []
    for ln, line in enumerate(text.splitlines(), 1):
        if line.startswith("v "):
            parts = line.split()
            if len(parts) < 4:
                raise FileFormatError(f"vertex needs 3 coordinates, got {line.strip()[:40]!r}",
                                      path=str(path), line=ln)
            vs.append(" ".join(parts[1:4]))
        elif faces and line.startswith("f "):
            try:
                poly = [int(tok.split("/")[0]) for tok in line.split()[1:]]
            except ValueError as e:
                raise FileFormatError(f"face record {line.strip()[:40]!r}: {e}", path=str(path), line=ln) from e
            if len(poly) < 3:
                raise FileFormatError(f"face needs at least 3 vertices, got {len(poly)}", path=str(path), line=ln)
            polys.append(poly)
    try:
        V = np.array(" ".join(vs).split(), dtype=float).reshape(-1, 3)
    except ValueError as e:
        raise FileFormatError(f"bad vertex coordinate: {e}", path=str(path)) from e
    if not np.all(np.isfinite(V)):
        raise FileFormatError("vertex coordinates must be finite", path=str(path))
    if not faces:
        return V, None
    n = len(V)
    out = []
    for poly in polys:
        p = [i - 1 if i > 0 else n + i for i in poly]
        if min(p) < 0 or max(p) >= n:
            raise FileFormatError(f"face index out of range 1..{n}: {poly}", path=str(path))
        out.append(p)
    return V, out


def _triangulate(polys: list[list[int]]) -> np.ndarray:
    tris = [(p[0], p[k], p[k + 1]) for p in polys for k in range(1, len(p) - 1)]
    return np.asarray(tris, dtype=np.int64).reshape(-1, 3)


def find_source(folder: str | Path) -> dict[str, Path]:
    """{shape name or 'generic_neutral_mesh': file} of an ICT model folder (.obj or .obj.gz)."""
    folder = Path(folder)
    if not folder.is_dir():
        raise FileFormatError("not a folder (give the ICT-FaceKit FaceXModel folder)", path=str(folder))
    files = {}
    for name in (NEUTRAL,) + ICT_SHAPES:
        for ext in (".obj", ".obj.gz"):
            p = folder / (name + ext)
            if p.is_file():
                files[name] = p
                break
    if NEUTRAL not in files:
        raise FileFormatError(f"no {NEUTRAL}.obj or {NEUTRAL}.obj.gz here", path=str(folder))
    if not (folder / "vertex_indices.json").is_file():
        raise FileFormatError("no vertex_indices.json here (it holds the landmark indices)", path=str(folder))
    return files


# ---------------------------------------------------------------- topology helpers

def _kabsch(A: np.ndarray, B: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Rotation R and translation t with B ~ A @ R.T + t (least squares)."""
    ca, cb = A.mean(0), B.mean(0)
    H = (A - ca).T @ (B - cb)
    U, _, Vt = np.linalg.svd(H)
    d = np.sign(np.linalg.det(Vt.T @ U.T))
    R = Vt.T @ np.diag([1.0, 1.0, d]) @ U.T
    return R, cb - ca @ R.T


def _rotation_pivot(R: np.ndarray, t: np.ndarray) -> tuple[np.ndarray, float, np.ndarray]:
    """Axis (unit), angle (rad) and the point on the axis nearest the origin's projection."""
    w, v = np.linalg.eig(R)
    axis = np.real(v[:, np.argmin(np.abs(w - 1.0))])
    axis = axis / np.linalg.norm(axis)
    if axis[0] < 0:
        axis = -axis
    angle = float(np.arccos(np.clip((np.trace(R) - 1) / 2, -1, 1)))
    # pivot p on the axis with R p + t = p (least squares; the axis direction is free)
    A = np.vstack([np.eye(3) - R, axis[None, :]])
    p = np.linalg.lstsq(A, np.concatenate([t, [0.0]]), rcond=None)[0]
    return axis, angle, p


def _sphere_fit(P: np.ndarray) -> tuple[np.ndarray, float]:
    A = np.hstack([2 * P, np.ones((len(P), 1))])
    b = (P ** 2).sum(1)
    x = np.linalg.lstsq(A, b, rcond=None)[0]
    c = x[:3]
    return c, float(np.sqrt(x[3] + c @ c))


# ---------------------------------------------------------------- import

@dataclass
class _Mesh:
    name: str
    role: str
    material: str
    src: np.ndarray          # source vertex indices (into the 26,719)
    F: np.ndarray            # triangles, local indices


def _submesh(name, role, material, verts: np.ndarray, F_all: np.ndarray) -> _Mesh:
    verts = np.asarray(verts, dtype=np.int64)
    local = -np.ones(int(F_all.max()) + 1, dtype=np.int64)
    local[verts] = np.arange(len(verts))
    keep = np.all(local[F_all] >= 0, axis=1)
    return _Mesh(name, role, material, verts, local[F_all[keep]].astype(np.int32))


def import_ict(src: str | Path, dest: str | Path, *, progress=None) -> Path:
    """Convert an ICT-FaceKit FaceXModel folder into a face folder at *dest*.

    Parameters
    ----------
    src : folder with ``generic_neutral_mesh.obj[.gz]``, the expression ``.obj[.gz]``
        files and ``vertex_indices.json`` (missing shapes are skipped and listed
        in ``face.json``'s ``expressions.missing``).
    dest : output folder (created); gets ``face.json``, PLY meshes,
        ``expressions.npz`` and the model's LICENSE / CREDITS when present.
    progress : optional callable(str) told which file is being read.
    """
    import trimesh

    src, dest = Path(src), Path(dest)
    files = find_source(src)
    from fapstream._files import load_json_file
    vidx = load_json_file(src / "vertex_indices.json")
    lm = vidx.get("idx_to_landmark_verts") if isinstance(vidx, dict) else None
    if not (isinstance(lm, list) and len(lm) == 68 and all(isinstance(i, int) for i in lm)):
        raise FileFormatError("idx_to_landmark_verts: expected 68 vertex indices",
                              path=str(src / "vertex_indices.json"))
    if progress:
        progress(str(files[NEUTRAL]))
    V_cm, polys = read_obj(files[NEUTRAL])
    n_all = PARTS["eyelashes_r"][1] + 1
    if len(V_cm) != n_all:
        raise FileFormatError(f"expected the light model's {n_all} vertices, got {len(V_cm)}",
                              path=str(files[NEUTRAL]))
    F_all = _triangulate(polys)
    V = V_cm * CM
    shapes: dict[str, np.ndarray] = {}
    for name in ICT_SHAPES:
        if name not in files:
            continue
        if progress:
            progress(str(files[name]))
        S, _ = read_obj(files[name], faces=False)
        if S.shape != V_cm.shape:
            raise FileFormatError(f"{len(S)} vertices, the neutral mesh has {len(V_cm)}", path=str(files[name]))
        shapes[name] = (S - V_cm) * CM

    rng = {k: np.arange(a, b + 1) for k, (a, b) in PARTS.items()}
    # gums and tongue are one connected part: the jaw carries what the model's own
    # jawOpen shape moves (lower gums, floor, tongue); the rest (palate, upper gums) stays
    gt = rng["gums_tongue"]
    if "jawOpen" in shapes:
        moving = np.linalg.norm(shapes["jawOpen"][gt], axis=1) > 1e-4
    else:
        moving = V[gt, 1] < np.median(V[gt, 1])
    skin_v = np.concatenate([rng["face"], rng["head_neck"], rng["mouth_socket"],
                             rng["eye_socket_l"], rng["eye_socket_r"]])
    meshes = [
        _submesh("skin", "skin", "skin", skin_v, F_all),
        _submesh("upper_teeth", "upper_teeth", "teeth", np.arange(UPPER_TEETH[0], UPPER_TEETH[1] + 1), F_all),
        _submesh("lower_teeth", "lower_teeth", "teeth", np.arange(LOWER_TEETH[0], LOWER_TEETH[1] + 1), F_all),
        _submesh("tongue", "tongue", "tongue", gt[moving], F_all),
        _submesh("palate", "other", "tongue", gt[~moving], F_all),
        _submesh("eye_l", "left_eye", "eye", rng["eyeball_l"], F_all),
        _submesh("eye_r", "right_eye", "eye", rng["eyeball_r"], F_all),
        _submesh("lashes_l", "other", "lashes", rng["eyelashes_l"], F_all),
        _submesh("lashes_r", "other", "lashes", rng["eyelashes_r"], F_all),
    ]
    by = {m.name: m for m in meshes}
    skin = by["skin"]
    Vs = V[skin.src]
    g2l = {int(g): i for i, g in enumerate(skin.src)}
    fp: dict[str, tuple[str, int]] = {}

    def skin_of(g: int) -> int:
        return g2l[int(g)]

    L = [int(i) for i in lm]
    # ---- outer lip (vermilion border): Multi-PIE 48..59 run from the right corner over the
    # upper lip to the left corner and back; 50/52 are the Cupid's-bow peaks (8.9/8.10)
    fp["8.4"], fp["8.3"] = ("skin", skin_of(L[48])), ("skin", skin_of(L[54]))
    fp["8.1"], fp["8.2"] = ("skin", skin_of(L[51])), ("skin", skin_of(L[57]))
    fp["8.9"], fp["8.10"] = ("skin", skin_of(L[50])), ("skin", skin_of(L[52]))
    fp["8.6"], fp["8.5"] = ("skin", skin_of(L[49])), ("skin", skin_of(L[53]))
    fp["8.7"], fp["8.8"] = ("skin", skin_of(L[56])), ("skin", skin_of(L[58]))
    # ---- inner lip: Multi-PIE 60..67 (right corner, upper 61-63, left corner, lower 65-67)
    # are the contact line of the closed lips; upper and lower lips are separate vertices
    # there (joined only far back, through the mouth socket), so the mouth can open
    for k, i in (("2.5", 60), ("2.7", 61), ("2.2", 62), ("2.6", 63), ("2.4", 64), ("2.8", 65),
                 ("2.3", 66), ("2.9", 67)):
        fp[k] = ("skin", skin_of(L[i]))
    # ---- chin and jaw line (Multi-PIE 8 = menton; 7/9 beside it; 3/13 towards the jaw angles)
    fp["2.1"] = ("skin", skin_of(L[8]))
    fp["2.11"], fp["2.12"] = ("skin", skin_of(L[9])), ("skin", skin_of(L[7]))
    fp["2.13"], fp["2.14"] = ("skin", skin_of(L[13])), ("skin", skin_of(L[3]))
    face_part = np.zeros(len(Vs), bool)
    face_part[:PARTS["face"][1] + 1] = True   # skin's first vertices are the face part, in order
    midline = face_part & (np.abs(Vs[:, 0]) < 1e-4)
    y21, y82 = Vs[fp["2.1"][1], 1], Vs[fp["8.2"][1], 1]
    band = midline & (Vs[:, 1] > y21 + 0.25 * (y82 - y21)) & (Vs[:, 1] < y82 - 0.35 * (y82 - y21))
    fp["2.10"] = ("skin", int(np.flatnonzero(band)[np.argmax(Vs[band, 2])]))   # chin boss: most forward
    # ---- eyelids: the lid margin's vertices nearest the Multi-PIE lid landmarks (left eye:
    # 42 inner corner, 43/44 upper lid, 45 outer corner, 46/47 lower lid; right eye 36-41)
    for (nu, nl, no, ni), (u1, u2, l1, l2, co, ci) in ((("3.1", "3.3", "3.7", "3.11"), (43, 44, 46, 47, 45, 42)),
                                                       (("3.2", "3.4", "3.12", "3.8"), (38, 37, 40, 41, 36, 39))):
        fp[no], fp[ni] = ("skin", skin_of(L[co])), ("skin", skin_of(L[ci]))
        for name, (a_, b_) in ((nu, (u1, u2)), (nl, (l1, l2))):
            target = 0.5 * (V[L[a_]] + V[L[b_]])
            cand = np.flatnonzero(face_part)
            fp[name] = ("skin", int(cand[np.argmin(np.linalg.norm(Vs[cand] - target, axis=1))]))
    # ---- brows (Multi-PIE 17-21 right brow from outside in, 22-26 left brow from inside out)
    fp["4.1"], fp["4.3"], fp["4.5"] = (("skin", skin_of(L[22])), ("skin", skin_of(L[24])),
                                       ("skin", skin_of(L[26])))
    fp["4.2"], fp["4.4"], fp["4.6"] = (("skin", skin_of(L[21])), ("skin", skin_of(L[19])),
                                       ("skin", skin_of(L[17])))
    # ---- nose (30 tip, 31/35 alae, 33 subnasale)
    fp["9.3"] = ("skin", skin_of(L[30]))
    fp["9.15"] = ("skin", skin_of(L[33]))
    fp["9.1"], fp["9.2"] = ("skin", skin_of(L[35])), ("skin", skin_of(L[31]))
    fp["9.4"], fp["9.5"] = ("skin", skin_of(L[32])), ("skin", skin_of(L[34]))
    fp["9.12"] = ("skin", skin_of(L[27]))

    def front_vertex(x, y):
        """The most forward face vertex within 3 mm of (x, y) in the front view."""
        d = np.hypot(Vs[:, 0] - x, Vs[:, 1] - y)
        cand = np.flatnonzero(face_part & (d < 0.003))
        if not cand.size:
            cand = np.flatnonzero(face_part)[[int(np.argmin(d[face_part]))]]
        return int(cand[np.argmax(Vs[cand, 2])])
    P = {k: Vs[v] for k, (m, v) in fp.items()}
    # cheeks: beside and above the outer mouth corners; cheekbones below the outer eye corners
    for k, s in (("5.1", 1), ("5.2", -1)):
        c = P["8.3"] if s > 0 else P["8.4"]
        fp[k] = ("skin", front_vertex(c[0] + s * 0.8 * abs(c[0]), c[1] + 0.006))
    for k, e in (("5.3", "3.7"), ("5.4", "3.12")):
        fp[k] = ("skin", front_vertex(P[e][0] * 0.85, 0.5 * (P[e][1] + P["9.15"][1])))
    # ---- eyeballs: centre and radius by a sphere fit of the sclera; 3.5/3.6 the iris front pole
    eyes = {}
    for side, fpn in (("l", "3.5"), ("r", "3.6")):
        m = by["eye_" + side]
        EV = V[m.src]
        sclera = np.arange(0, IRIS[side][0] - m.src[0])
        c, r = _sphere_fit(EV[sclera])
        iris = np.arange(IRIS[side][0] - m.src[0], IRIS[side][1] - m.src[0] + 1)
        pole = int(iris[np.argmax(EV[iris, 2] - c[2])])
        fp[fpn] = ("eye_" + side, pole)
        eyes[side] = {"mesh": "eye_" + side, "center": [float(x) for x in c], "radius": float(r)}
    # ---- tongue: tip = most forward tongue vertex near the midline whose normal side is up
    # (the front of the dorsum; the lower gum's labial face lies in front of the incisors);
    tm = by["tongue"]
    TV = V[tm.src]
    lt = V[LOWER_TEETH[0]:LOWER_TEETH[1] + 1]
    inc_z = float(np.percentile(lt[np.abs(lt[:, 0]) < 0.004, 2], 10))    # lingual face of the incisors
    mid = np.abs(TV[:, 0]) < 0.0015
    top_y = float(TV[mid, 1].max())
    inside = mid & (TV[:, 2] < inc_z) & (TV[:, 1] > top_y - 0.012)
    tip = int(np.flatnonzero(inside)[np.argmax(TV[inside, 2])])
    tz = TV[tip, 2]
    dors = mid & (TV[:, 1] > TV[tip, 1])

    def dorsum_at(z):
        cand = np.flatnonzero(dors & (np.abs(TV[:, 2] - z) < 0.004))
        return int(cand[np.argmax(TV[cand, 1])])
    back_z = float(TV[dors, 2].min())
    centre = dorsum_at(tz - 0.45 * (tz - back_z))
    blade = dorsum_at(tz - 0.18 * (tz - back_z))
    back = dorsum_at(tz - 0.72 * (tz - back_z))
    root = dorsum_at(back_z + 0.004)
    fp["6.1"], fp["6.2"] = ("tongue", tip), ("tongue", centre)
    zc = TV[blade, 2]
    ring = np.flatnonzero((np.abs(TV[:, 2] - zc) < 0.0025) & (TV[:, 1] > TV[blade, 1] - 0.006))
    side_l = int(ring[np.argmax(TV[ring, 0])])
    side_r = int(ring[np.argmin(TV[ring, 0])])
    fp["6.3"], fp["6.4"] = ("tongue", side_l), ("tongue", side_r)
    zt = 0.5 * (TV[tip, 2] + zc)
    ring2 = np.flatnonzero((np.abs(TV[:, 2] - zt) < 0.0025) & (TV[:, 1] > TV[tip, 1] - 0.004))
    sl2 = int(ring2[np.argmax(TV[ring2, 0])])
    sr2 = int(ring2[np.argmin(TV[ring2, 0])])
    extra = {"tongue.root": ("tongue", root, {}), "tongue.back": ("tongue", back, {"6.2": 0.5}),
             "tongue.blade": ("tongue", blade, {"6.1": 0.5, "6.2": 0.5}),
             "tongue.side_l": ("tongue", sl2, {"6.1": 0.5, "6.3": 0.5}),
             "tongue.side_r": ("tongue", sr2, {"6.1": 0.5, "6.4": 0.5})}
    # ---- jaw: the rotation of the lower teeth in the model's own jawOpen shape
    lt_idx = np.arange(LOWER_TEETH[0], LOWER_TEETH[1] + 1)
    if "jawOpen" in shapes:
        R, t = _kabsch(V[lt_idx], V[lt_idx] + shapes["jawOpen"][lt_idx])
        axis, angle, pivot = _rotation_pivot(R, t)
        pivot = pivot + axis * (0.0 - pivot[0]) / axis[0] if abs(axis[0]) > 0.5 else pivot
    else:
        axis, angle, pivot = np.array([1.0, 0, 0]), 0.0, np.array([0.0, P["9.12"][1] - 0.01, 0.0])
    # the head pivot (7.1, top of the spine): below the ears, behind the jaw pivot
    head_pivot = [0.0, float(pivot[1] - 0.035), float(pivot[2] - 0.02)]

    mw = float(P["8.3"][0] - P["8.4"][0])
    k = mw / 0.0490    # the default head's curve radii are for a 49 mm mouth
    curves = _curves(k)
    colors = _colors(V, by, fp, P, lm=L)

    dest.mkdir(parents=True, exist_ok=True)
    mesh_specs = {}
    for m in meshes:
        Vm = V[m.src].astype(np.float32)
        C = (np.clip(colors[m.name], 0, 1) * 255).round().astype(np.uint8)
        tm_ = trimesh.Trimesh(Vm, m.F, vertex_colors=C, process=False)
        (dest / f"{m.name}.ply").write_bytes(tm_.export(file_type="ply", encoding="binary"))
        mesh_specs[m.name] = {"file": f"{m.name}.ply", "role": m.role, "material": m.material}
    # sparse expression deltas, per mesh, in that mesh's local vertex order
    arrays: dict[str, np.ndarray] = {}
    for sname, D in shapes.items():
        for m in meshes:
            Dm = D[m.src]
            nz = np.flatnonzero(np.abs(Dm).max(1) > DELTA_EPS_M)
            if nz.size:
                arrays[f"{sname}/{m.name}/idx"] = nz.astype(np.int32)
                arrays[f"{sname}/{m.name}/delta"] = Dm[nz].astype(np.float32)
    np.savez_compressed(dest / "expressions.npz", **arrays)
    for fname in ("LICENSE", "CREDITS.md"):
        if (src / fname).is_file():
            shutil.copyfile(src / fname, dest / fname)
    manifest = {
        "format": "fapstream-face", "version": 1, "name": "ICT-FaceKit light (fapstream import)",
        "units": "m",
        "license": "MIT, Copyright (c) 2020 USC Institute for Creative Technologies (see LICENSE)",
        "source": "ICT-FaceKit FaceXModel (github.com/ICT-VGL/ICT-FaceKit), converted by fapstream face import-ict",
        "meshes": mesh_specs,
        "materials": {
            "skin": {"color": [1, 1, 1, 1], "vertex_colors": True, "roughness": 0.6, "metallic": 0.0},
            "teeth": {"color": [1, 1, 1, 1], "vertex_colors": True, "roughness": 0.35, "metallic": 0.0},
            "tongue": {"color": [1, 1, 1, 1], "vertex_colors": True, "roughness": 0.45, "metallic": 0.0},
            "eye": {"color": [1, 1, 1, 1], "vertex_colors": True, "roughness": 0.2, "metallic": 0.0},
            "lashes": {"color": [1, 1, 1, 1], "vertex_colors": True, "roughness": 0.8, "metallic": 0.0,
                       "double_sided": True},
        },
        "feature_points": {**{k: {"mesh": m, "vertex": int(v)} for k, (m, v) in sorted(fp.items(), key=_fp_key)},
                           "7.1": {"position": head_pivot}},
        "extra_points": {k: {"mesh": m, "vertex": int(v), "follow": f} for k, (m, v, f) in extra.items()},
        "curves": curves,
        "jaw": {"pivot": [float(x) for x in pivot], "axis": [float(x) for x in axis],
                "rigid": ["lower_teeth", "tongue"], "skin": "skin",
                "jaw_points": ["2.1", "2.3", "2.8", "2.9", "8.2", "8.7", "8.8", "2.10", "2.11", "2.12"],
                "fixed_points": ["2.2", "2.6", "2.7", "8.1", "8.5", "8.6", "9.15", "5.3", "5.4",
                                 "2.13", "2.14", "9.1", "9.2"],
                "radius": round(0.07 * k, 5)},
        "head": {"pivot": head_pivot},
        "eyes": {"left": eyes["l"], "right": eyes["r"]},
        "follow": {"lashes_l": "skin", "lashes_r": "skin"},
        # the skin's first vertices are the model's parts 0-4 in order, so the socket keeps its range
        "regions": {"mouth_interior": {"skin": [list(PARTS["mouth_socket"])]}},
        "expressions": {"file": "expressions.npz", "names": list(shapes),
                        "missing": [s for s in ICT_SHAPES if s not in shapes],
                        "jaw_open_angle_rad": round(angle, 5)},
    }
    (dest / "face.json").write_text(json.dumps(manifest, indent=1) + "\n")
    return dest


def _fp_key(kv):
    g, i = kv[0].split(".")
    return (int(g), int(i))


def _curves(k: float) -> list[dict]:
    """DESIGN §8.5's curve table with the default head's radii scaled by mouth width ratio *k*."""
    from .default_face import _curves as default_curves
    out = []
    for c in default_curves():
        if c["mesh"] == "ears":
            continue            # the ICT head's ears are part of the skin; no ear FPs (65-68 disabled)
        c = dict(c)
        c["radius"] = round(c["radius"] * k, 5)
        if c["name"] in ("eye_l", "eye_r"):
            c["radius"] = round(c["radius"] * 1.3, 5)   # the ICT lids are fuller than ours
        out.append(c)
    return out


def _colors(V, by, fp, P, lm) -> dict[str, np.ndarray]:
    """Per-mesh vertex colours (n, 4): skin with lips, brows and hair painted, parts by material."""
    from matplotlib.path import Path as MPath
    out = {}
    skin = by["skin"]
    Vs = V[skin.src]
    C = np.tile(np.array(_SKIN + (1.0,)), (len(Vs), 1))
    # lips: inside the outer lip contour (front projection) and in front of the mouth socket
    outer = np.array([Vs[fp[k][1]][:2] for k in ("8.4", "8.6", "8.9", "8.1", "8.10", "8.5", "8.3",
                                                  "8.7", "8.2", "8.8")])
    path = MPath(np.vstack([outer, outer[:1]]))
    n_face = PARTS["face"][1] + 1
    inside = np.zeros(len(Vs), bool)
    inside[:n_face] = path.contains_points(Vs[:n_face, :2], radius=-0.0004)
    # soften: distance to the contour (in the plane) blends skin -> lip over 1.2 mm
    from scipy.spatial import cKDTree
    dense = np.vstack([np.linspace(outer[i], outer[(i + 1) % len(outer)], 12) for i in range(len(outer))])
    d = cKDTree(dense).query(Vs[:, :2])[0]
    w = np.where(inside, np.clip(d / 0.0012, 0, 1), 0.0)
    C[:, :3] = C[:, :3] * (1 - w[:, None]) + np.array(_LIP) * w[:, None]
    # mouth socket: dark red, darker with depth behind the lips
    a, b = PARTS["mouth_socket"]
    sock = np.arange(a, b + 1)    # the skin mesh is parts 0-4 in source order: local = source index
    z_lip = float(Vs[fp["2.2"][1], 2])
    # lit like skin (no occlusion in the renderer), so it is painted dark within 8 mm of the lips
    depth = np.clip((z_lip - Vs[sock, 2]) / 0.008, 0, 1)[:, None]
    C[sock, :3] = np.array(_LIP) * (1 - depth) * 0.5 + np.array(_SOCKET) * (0.5 + 0.5 * depth)
    # eye sockets (inner lid, conjunctiva): pinkish
    for part in ("eye_socket_l", "eye_socket_r"):
        a, b = PARTS[part]
        C[a:b + 1, :3] = (0.80, 0.55, 0.50)
    # brows: a band around the landmark brow lines
    for seg in ((17, 18, 19, 20, 21), (22, 23, 24, 25, 26)):
        pts = np.vstack([np.linspace(V[lm[seg[i]]], V[lm[seg[i + 1]]], 10) for i in range(len(seg) - 1)])
        dd, _ = cKDTree(pts).query(Vs[:n_face])
        wb = np.clip(1.0 - (dd - 0.0025) / 0.0015, 0, 1) * 0.85
        C[:n_face, :3] = C[:n_face, :3] * (1 - wb[:, None]) + np.array(_BROW) * wb[:, None]
    # hair: the scalp above and behind the hairline (a plane tilted back from the forehead top)
    y_top = float(Vs[:n_face, 1].max())
    hair = (Vs[:, 1] - (y_top - 0.025)) + 0.35 * (-Vs[:, 2] + 0.0)
    wh = np.clip(hair / 0.01, 0, 1)[:, None]
    C[:, :3] = C[:, :3] * (1 - wh) + np.array(_HAIR) * wh
    out["skin"] = C.astype(np.float32)

    def flat(n, rgb):
        return np.tile(np.array(rgb + (1.0,), np.float32), (n, 1))
    out["upper_teeth"] = flat(len(by["upper_teeth"].src), _TEETH)
    out["lower_teeth"] = flat(len(by["lower_teeth"].src), _TEETH)
    out["tongue"] = flat(len(by["tongue"].src), _TONGUE)
    # tongue vs lower gum: gum where the vertex is outside the tongue's body (near the teeth)
    TV = V[by["tongue"].src]
    lt = V[LOWER_TEETH[0]:LOWER_TEETH[1] + 1]
    dg = cKDTree(lt).query(TV)[0]
    out["tongue"][dg < 0.004, :3] = _GUM
    out["palate"] = flat(len(by["palate"].src), _GUM)
    for side in ("l", "r"):
        # the sclera sphere has a clear cornea cap in front of the recessed iris disc; opaque
        # here, so the cap is painted with the iris and pupil (by angle from the eye's axis)
        m = by["eye_" + side]
        Ce = flat(len(m.src), _SCLERA)
        EV = V[m.src]
        centre, radius = _sphere_fit(EV[:IRIS[side][0] - m.src[0]])
        pole = EV[fp["3.5" if side == "l" else "3.6"][1]]
        axis = (pole - centre) / np.linalg.norm(pole - centre)
        u = EV - centre
        ang = np.arccos(np.clip(u @ axis / np.linalg.norm(u, axis=1), -1, 1))
        # why: an adult's visible iris is ~11.8 mm across, a pupil in daylight ~4 mm
        Ce[ang < np.arcsin(min(0.0059 / radius, 1.0)), :3] = _IRIS
        Ce[ang < np.arcsin(min(0.0020 / radius, 1.0)), :3] = _PUPIL
        out["eye_" + side] = Ce
        out["lashes_" + side] = flat(len(by["lashes_" + side].src), _LASH)
    return out


# ---------------------------------------------------------------- expressions

class Expressions:
    """The face's expression shapes as one sparse matrix per mesh.

    ``pose(weights)``: {mesh: rest + sum_k w_k delta_k}, weights by name or as an
    array in ``names`` order (float, usually 0..1).
    """

    def __init__(self, face, names: list[str], deltas: dict[str, object]):
        self.face = face
        self.names = tuple(names)
        self._index = {n: i for i, n in enumerate(self.names)}
        self._D = deltas     # mesh -> CSR (n*3, K)
        self._rest = {k: np.asarray(V, np.float32) for k, (V, _) in face.meshes.items()}

    def weights_array(self, weights) -> np.ndarray:
        if isinstance(weights, Mapping):
            w = np.zeros(len(self.names))
            for k, v in weights.items():
                if k not in self._index:
                    raise KeyError(f"unknown expression shape {k!r}")
                w[self._index[k]] = float(v)
            return w
        w = np.asarray(weights, float)
        if w.shape != (len(self.names),):
            raise ValueError(f"weights must have shape ({len(self.names)},), got {w.shape}")
        return w

    def delta(self, mesh: str) -> object:
        """CSR (n*3, K) of *mesh* (rows x0, y0, z0, x1, ...), or None when no shape moves it."""
        return self._D.get(mesh)

    def pose(self, weights) -> dict[str, np.ndarray]:
        w = self.weights_array(weights).astype(np.float32)
        out = {}
        for name, V0 in self._rest.items():
            D = self._D.get(name)
            out[name] = V0 + (D @ w).reshape(-1, 3) if D is not None else V0.copy()
        return out


def load_expressions(face) -> Expressions:
    """The expression shapes of a face whose ``face.json`` has an ``expressions`` section."""
    import scipy.sparse as sp
    if face.path is None:
        raise FileFormatError("the face was not loaded from a folder; it has no expressions file")
    man = json.loads(Path(face.path).read_text())
    spec = man.get("expressions")
    if spec is None:
        raise FileFormatError("the face has no expression shapes (no 'expressions' section); driving it by "
                              "ARKit shapes needs a face that has them, e.g. --face ict", path=str(face.path))
    if not isinstance(spec, dict) or not isinstance(spec.get("file"), str) or not isinstance(spec.get("names"), list):
        raise FileFormatError("expressions: expected {\"file\": ..., \"names\": [...]}", path=str(face.path))
    path = Path(face.path).parent / spec["file"]
    names = [str(n) for n in spec["names"]]
    try:
        z = np.load(path, allow_pickle=False)
    except (OSError, ValueError) as e:
        raise FileFormatError(f"cannot read expressions: {e}", path=str(path)) from e
    deltas = {}
    with z:
        keys = set(z.files)
        for mesh, (V, _) in face.meshes.items():
            rows, cols, vals = [], [], []
            for k, s in enumerate(names):
                if f"{s}/{mesh}/idx" not in keys:
                    continue
                idx = z[f"{s}/{mesh}/idx"].astype(np.int64)
                d = z[f"{s}/{mesh}/delta"].astype(np.float32)
                if d.shape != (len(idx), 3) or (idx.size and (idx.min() < 0 or idx.max() >= len(V))):
                    raise FileFormatError(f"{s}/{mesh}: indices or deltas do not fit the mesh's {len(V)} "
                                          "vertices", path=str(path))
                rows.append((idx[:, None] * 3 + np.arange(3)).ravel())
                cols.append(np.full(idx.size * 3, k))
                vals.append(d.ravel())
            if rows:
                deltas[mesh] = sp.csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                                             shape=(len(V) * 3, len(names)), dtype=np.float32)
    return Expressions(face, names, deltas)
