"""Per-frame deformation: FAPs -> feature-point displacements -> curves -> vertices.

``Rig(face, scheme="extended", cache_dir=None)`` binds the face once
(``bind.py``); ``rig.deform(fap_values)`` returns ``{mesh: vertices (n, 3)}``
for a (68,) vector of FAP values (index = FAP - 1, in FAP units):

1. translational FAPs move their feature points by value x FAPU x direction
   (``fapstream.fap``), one matrix product ``dP = G @ fap``; extra points
   (``tongue.blade`` ...) follow their FAP-driven neighbours by fixed weights;
   FAP 47 (tongue roll, AU) raises the tongue sides 6.3/6.4 by angle x half-width;
2. curve samples move by ``dS = B @ dP`` (spline bases) and each mesh by
   ``V + W @ dS`` (the extended scheme of DESIGN §8.4 with the falloff w_f and
   its overlap scaling, docs/faces.md §2.4, or the seed's ``basic`` one);
3. the jaw (FAP 3 open as a rotation about the jaw pivot solved so FP 2.1
   moves down by exactly v x MNS, plus the forward slide that keeps 2.1 from
   moving back; FAP 14 thrust and FAP 15 shift as a translation) carries the lower
   teeth and tongue rigidly and the skin by its jaw weights; eyelid skin is kept
   outside the eyeballs;
4. eyeballs rotate about their centres (FAPs 23-26: yaw + = left, pitch + =
   down, AU = 1e-5 rad) and move forward (27/28, ES); pupils dilate (29/30:
   the pupil's diameter grows by value x IRISD) where the face gives the
   pupil and iris angles;
5. the head rotation (48 pitch + = down, 49 yaw + = left, 50 roll + = right)
   turns everything about the head pivot (FP 7.1).

No Python loop over vertices. Normals: ``rig.normals(mesh, vertices)``.
"""
from __future__ import annotations

from pathlib import Path
from typing import Mapping

import numpy as np

from fapstream.fap import AU_RAD, FAPS, N_FAPS

from .bind import Binding, bind
from .face import Face, load_face
from .geometry import rotation

__all__ = ["Rig", "rotation", "JAW_FAPS", "EYE_FAPS", "HEAD_FAPS", "SPECIAL_FAPS", "VertexNormals"]

JAW_FAPS = (3, 14, 15)            # rigid jaw motion, not feature-point translations
EYE_FAPS = tuple(range(23, 31))   # eyeball rotations, thrust, pupils
HEAD_FAPS = (48, 49, 50)
TONGUE_ROLL = 47
SPECIAL_FAPS = frozenset(JAW_FAPS + EYE_FAPS + HEAD_FAPS + (TONGUE_ROLL,))


class VertexNormals:
    """Area-weighted vertex normals of one triangle mesh, via a sparse vertex-face matrix.

    Per frame: 3 one-dimensional gathers (x, y, z at all 3m corners), the edge
    vectors and cross product in place on (3, m) float32 rows, one sparse
    mat-vec with the block-diagonal incidence diag(A, A, A) (A: vertex x face,
    1 where the vertex is a corner) and an in-place normalisation - ~20 %
    faster than per-corner gathers + an (n, m) @ (m, 3) product, ~10x faster
    than ``np.add.at`` at 20k vertices (benchmarks/rig.py).
    """

    def __init__(self, F: np.ndarray, n_vertices: int) -> None:
        import scipy.sparse as sp
        F = np.asarray(F, dtype=np.int64)
        m = len(F)
        self.m, self.n = m, n_vertices
        rows = F.reshape(-1)
        cols = np.repeat(np.arange(m), 3)
        self.A = sp.csr_matrix((np.ones(3 * m, np.float32), (rows, cols)), shape=(n_vertices, m))
        self.A3 = sp.block_diag([self.A] * 3, format="csr").astype(np.float32)
        self.F0, self.F1, self.F2 = F[:, 0].copy(), F[:, 1].copy(), F[:, 2].copy()
        self._corners = np.ascontiguousarray(F.T).reshape(-1)   # all F0, then F1, then F2

    def __call__(self, V: np.ndarray) -> np.ndarray:
        m, n = self.m, self.n
        x, y, z = np.ascontiguousarray(np.asarray(V, np.float32).T)
        c = self._corners
        X, Y, Z = x[c].reshape(3, m), y[c].reshape(3, m), z[c].reshape(3, m)
        X[1:] -= X[0]
        Y[1:] -= Y[0]
        Z[1:] -= Z[0]
        (ux, wx), (uy, wy), (uz, wz) = X[1:], Y[1:], Z[1:]
        fn = np.empty(3 * m, np.float32)
        fx, fy, fz = fn[:m], fn[m:2 * m], fn[2 * m:]
        np.multiply(uy, wz, out=fx)
        fx -= uz * wy
        np.multiply(uz, wx, out=fy)
        fy -= ux * wz
        np.multiply(ux, wy, out=fz)
        fz -= uy * wx
        vn = (self.A3 @ fn).reshape(3, n)
        inv = np.einsum("ij,ij->j", vn, vn)
        np.sqrt(inv, out=inv)
        np.maximum(inv, 1e-20, out=inv)
        np.divide(1.0, inv, out=inv)
        out = np.empty((n, 3), np.float32)
        np.multiply(vn, inv, out=out.T)
        return out


class Rig:
    """A bound face: ``deform(fap_values) -> {mesh: vertices}``.

    Parameters
    ----------
    face : Face, a face folder path, or None for the default face.
    scheme : "extended" (DESIGN §8.4, with the falloff w_f and its overlap scaling,
        docs/faces.md §2.4) or "basic" (the seed's).
    cache_dir : folder for the binding cache (keyed by the face's content hash); None = no cache.
    """

    def __init__(self, face: Face | str | Path | None = None, scheme: str = "extended",
                 cache_dir: str | Path | None = None) -> None:
        self.face = face if isinstance(face, Face) else load_face(face)
        self.scheme = scheme
        self.binding: Binding = bind(self.face, scheme, cache_dir)
        f = self.face
        self.fapu = f.fapu
        self._rest = {k: np.asarray(V, np.float32) for k, (V, _) in f.meshes.items()}
        self._disabled = np.zeros(N_FAPS, bool)
        for n in f.disabled_faps:
            self._disabled[n - 1] = True
        names = self.binding.point_names
        col = {p: i for i, p in enumerate(names)}
        P = len(names)
        # G: (P*3, 68) translational FAP -> control-point displacement
        G = np.zeros((P, 3, N_FAPS))
        for fp_ in FAPS[2:]:
            if fp_.number in SPECIAL_FAPS or fp_.fp not in col or self._disabled[fp_.index]:
                continue
            vec = fp_.vector
            if vec is None:
                continue
            G[col[fp_.fp], :, fp_.index] += np.asarray(vec) * self.fapu[fp_.unit]
        # tongue roll: sides rise by angle x half-width (concave upward)
        if not self._disabled[TONGUE_ROLL - 1] and "6.3" in col and "6.4" in col:
            half = 0.5 * abs(f.feature_points["6.3"][0] - f.feature_points["6.4"][0])
            for p in ("6.3", "6.4"):
                G[col[p], 1, TONGUE_ROLL - 1] += AU_RAD * half
        # extra points follow their neighbours
        Fm = np.eye(P)
        for ename, (_, _, follow) in f.extra_points.items():
            if ename in col:
                for src, w in follow.items():
                    Fm[col[ename], col[src]] += w
        G = np.einsum("pq,qaf->paf", Fm, G)
        self._G = G.reshape(P * 3, N_FAPS)
        self._B = self.binding.B.astype(np.float32)
        self._W = self.binding.W
        jaw = f.jaw
        self._jaw_piv = np.asarray(jaw["pivot"], float)
        self._jaw_axis = np.asarray(jaw["axis"], float)
        self._jaw_rigid = set(jaw["rigid"])
        self._skin = jaw["skin"]
        self._jw = self.binding.jaw_weight.astype(np.float32)[:, None]
        self._chin = np.asarray(f.feature_points["2.1"], float)
        self._head_piv = np.asarray(f.head_pivot, float)
        self._eyes = {}
        for side, e in f.eyes.items():
            c = np.asarray(e["center"], float)
            R = float(e["radius"])
            Vs = self._rest[self._skin].astype(float)
            d = np.linalg.norm(Vs - c, axis=1)
            lid = np.where(d < 2.0 * R)[0]
            clear = float(np.min(d[lid]) - R) if lid.size else 0.0
            info = dict(mesh=e["mesh"], center=c, radius=R, lid=lid,
                        clear=max(0.0, min(clear, 0.1 * R)),
                        yaw=23 if side == "left" else 24, pitch=25 if side == "left" else 26,
                        thrust=27 if side == "left" else 28, dilate=29 if side == "left" else 30)
            if "pupil_angle" in e and "iris_angle" in e:
                # pupil dilation moves the vertices inside the iris along the sphere
                loc = self._rest[e["mesh"]].astype(float) - c
                r_ = np.linalg.norm(loc, axis=1)
                th = np.arccos(np.clip(loc[:, 2] / np.maximum(r_, 1e-12), -1, 1))
                sel = np.where(th < float(e["iris_angle"]))[0]
                info.update(iris_idx=sel, iris_r=r_[sel], iris_th=th[sel],
                            iris_phi=np.arctan2(loc[sel, 1], loc[sel, 0]),
                            pupil_angle=float(e["pupil_angle"]), iris_angle=float(e["iris_angle"]))
            self._eyes[side] = info
        self._normals = {k: VertexNormals(F, len(V)) for k, (V, F) in f.meshes.items()}
        # meshes that follow another (eyelashes on the lids): each vertex copies the
        # displacement of its nearest vertex there
        self._follow = {}
        if f.follow:
            from scipy.spatial import cKDTree
            for m, target in f.follow.items():
                nn = cKDTree(self._rest[target]).query(self._rest[m])[1]
                self._follow[m] = (target, nn)

    # -------------------------------------------------------------- pieces
    def point_displacements(self, fap_values: np.ndarray) -> np.ndarray:
        """(P, 3) displacement of every control point (``binding.point_names``)."""
        fap = np.asarray(fap_values, float)
        return (self._G @ fap).reshape(-1, 3)

    def jaw_transform(self, fap_values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(R, t) of the jaw: x -> pivot + R (x - pivot) + t, with 2.1 moving down v3 x MNS."""
        fap = np.asarray(fap_values, float)
        d = fap[2] * self.fapu["MNS"]
        t = np.array([-fap[14] * self.fapu["MW"], 0.0, fap[13] * self.fapu["MNS"]])
        if self._disabled[2] or d == 0.0:
            return np.eye(3), t
        r = self._chin - self._jaw_piv
        # solve (R(th) r - r)_y = -d by Newton from the small-angle guess
        lever = np.cross(self._jaw_axis, r)[1]
        th = -d / lever if abs(lever) > 1e-12 else 0.0
        for _ in range(6):
            R = rotation(self._jaw_axis, th)
            f = (R @ r - r)[1] + d
            dR = np.cross(self._jaw_axis, R @ r)[1]
            if abs(dR) < 1e-15:
                break
            th -= f / dR
        R = rotation(self._jaw_axis, th)
        # the condyles slide forward as the jaw opens: FP 2.1 moves straight down (MPEG-4
        # FAP 3 is a vertical displacement), not down-and-back as a pure hinge would move it
        t = t + np.array([0.0, 0.0, -(R @ r - r)[2]])
        return R, t

    def head_rotation(self, fap_values: np.ndarray) -> np.ndarray:
        fap = np.asarray(fap_values, float)
        pitch, yaw, roll = (fap[47] * AU_RAD, fap[48] * AU_RAD, fap[49] * AU_RAD)
        return rotation((0, 1, 0), yaw) @ rotation((1, 0, 0), pitch) @ rotation((0, 0, 1), roll)

    # -------------------------------------------------------------- frame
    def deform(self, fap_values: np.ndarray | Mapping[int, float]) -> dict[str, np.ndarray]:
        """Deformed vertices of every mesh for one frame.

        Parameters
        ----------
        fap_values : (68,) FAP values in FAP units (index = FAP number - 1), or
            ``{fap_number: value}``. Slots 1-2 (viseme, expression) are ignored.
        """
        if isinstance(fap_values, Mapping):
            arr = np.zeros(N_FAPS)
            for n, v in fap_values.items():
                arr[int(n) - 1] = v
            fap = arr
        else:
            fap = np.asarray(fap_values, float)
            if fap.shape != (N_FAPS,):
                raise ValueError(f"fap_values must have shape ({N_FAPS},), got {fap.shape}")
        fap = np.where(self._disabled, 0.0, fap)
        fap[:2] = 0.0
        dS = (self._B @ self.point_displacements(fap).astype(np.float32)) if self._B.size else None
        Rj, tj = self.jaw_transform(fap)
        jaw_on = not (np.allclose(Rj, np.eye(3)) and not np.any(tj))
        Rh = self.head_rotation(fap)
        head_on = not np.allclose(Rh, np.eye(3))
        out: dict[str, np.ndarray] = {}
        piv = self._jaw_piv.astype(np.float32)
        for name, V0 in self._rest.items():
            W = self._W.get(name)
            V = V0 + W @ dS if (W is not None and dS is not None and W.nnz) else V0.copy()
            if jaw_on and (name in self._jaw_rigid or name == self._skin):
                J = (V - piv) @ Rj.T.astype(np.float32) + piv + tj.astype(np.float32)
                if name == self._skin:
                    V = V + self._jw * (J - V)
                else:
                    V = J
            out[name] = V
        for side, e in self._eyes.items():
            c = e["center"] + np.array([0.0, 0.0, fap[e["thrust"] - 1] * self.fapu["ES"]])
            yaw, pitch = fap[e["yaw"] - 1] * AU_RAD, fap[e["pitch"] - 1] * AU_RAD
            dil = fap[e["dilate"] - 1]
            if yaw or pitch or c[2] != e["center"][2] or (dil and "iris_idx" in e):
                R = rotation((0, 1, 0), yaw) @ rotation((1, 0, 0), pitch)
                Ve = self._rest[e["mesh"]] - e["center"].astype(np.float32)
                if dil and "iris_idx" in e:
                    Ve = Ve.copy()
                    Ve[e["iris_idx"]] = self._dilate(e, dil)
                out[e["mesh"]] = (Ve @ R.T.astype(np.float32) + c).astype(np.float32)
            # eyelids slide over the eyeball instead of sinking into it
            skin = out[self._skin]
            lid = e["lid"]
            if lid.size:
                v = skin[lid] - c.astype(np.float32)
                d = np.sqrt(np.einsum("ij,ij->i", v, v))
                rmin = e["radius"] + e["clear"]
                push = d < rmin
                if np.any(push):
                    if out[self._skin] is self._rest[self._skin]:
                        out[self._skin] = skin = skin.copy()
                    skin[lid[push]] = c + v[push] * (rmin / np.maximum(d[push], 1e-12))[:, None]
        for m, (target, nn) in self._follow.items():
            out[m] = self._rest[m] + (out[target][nn] - self._rest[target][nn])
        if head_on:
            hp = self._head_piv.astype(np.float32)
            Rt = Rh.T.astype(np.float32)
            for name in out:
                out[name] = (out[name] - hp) @ Rt + hp
        return out

    def _dilate(self, e: dict, value: float) -> np.ndarray:
        """Iris-disc vertices (local to the eye centre) with the pupil diameter grown by value x IRISD."""
        p0, pi = e["pupil_angle"], e["iris_angle"]
        p1 = float(np.clip(p0 + 0.5 * value * self.fapu["IRISD"] / e["radius"], 0.3 * p0, 0.9 * pi))
        th = e["iris_th"]
        th2 = np.where(th < p0, th * (p1 / p0), p1 + (th - p0) * (pi - p1) / (pi - p0))
        r, ph = e["iris_r"], e["iris_phi"]
        return np.stack([r * np.sin(th2) * np.cos(ph), r * np.sin(th2) * np.sin(ph), r * np.cos(th2)], 1)

    def normals(self, mesh: str, vertices: np.ndarray) -> np.ndarray:
        """Unit vertex normals (n, 3) float32 of *mesh* posed as *vertices*."""
        return self._normals[mesh](vertices)

    def feature_point_positions(self, posed: Mapping[str, np.ndarray]) -> dict[str, np.ndarray]:
        """Positions of the vertex-bound feature points in a posed face (``deform`` output)."""
        out = {}
        for fp_id, (mesh, vi) in self.face.fp_vertex.items():
            out[fp_id] = np.asarray(posed[mesh][vi], float)
        for fp_id, (mesh, idx) in getattr(self.face, "fp_multi", {}).items():
            out[fp_id] = np.asarray(posed[mesh][idx], float).mean(0)
        return out

    def __repr__(self) -> str:
        return f"Rig({self.face.name!r}, scheme={self.scheme!r}, vertices={self.face.n_vertices})"
