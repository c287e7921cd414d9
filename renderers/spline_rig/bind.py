"""Binding a face once: imprints, deformation zones, the sparse matrix ``W``, jaw weights.

For each curve (DESIGN §8.3):

1. sample the neutral spline at M points (``splines.spline_basis``);
2. **imprint**: each sample's nearest vertex of the curve's mesh; a sample
   that sits on a control point imprints that point's own vertex, and near
   ties (CANDIDE's closed mouth has upper and lower inner-lip vertices in the
   same place) go to the vertex geodesically closer to the sample's own
   segment; a vertex claimed by several samples keeps the nearest one;
3. **zones**: multi-source Dijkstra over the mesh edges (edge lengths) from
   the imprints, cut at the zone radius ``r``: every vertex reached stores
   its nearest sample ``j_k`` and distance ``D_k``.

The per-vertex weights of the chosen scheme are baked into ``W`` (vertices x
all samples, CSR, float32) so a frame is ``V + W @ dS``.

The jaw weight of a skin vertex (1 = moves with the jaw) is an inverse-distance
blend over geodesic distances to the jaw's anchor points: 1 at the chin
points, ``lower_lip_share`` (scaled by the rotation's own lever arm and by the
share of the lip FAPs that reaches the point, ``jaw_weights``) at the
lower-lip points, 0 at the fixed points, faded to 0 at ``radius`` from the
nearest jaw point.

Results are cached in ``cache_dir`` (only when given) under the face's
content hash.
"""
from __future__ import annotations

import logging
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from fapstream.frames import JAW_OPEN_FAPU

from .face import Curve, Face
from .geometry import rotation
from .splines import chord_parameter, sample_parameters, spline_basis

__all__ = ["Binding", "bind", "edge_graph", "weights_of", "SCHEMES"]

log = logging.getLogger(__name__)
SCHEMES = ("extended", "basic")
_CACHE_VERSION = 8  # 8: overlapping zones scaled by 1 - prod(1 - w_f w_o), imprints kept; 7: jaw at 700
_LOWER_LIP_POINTS = ("2.3", "2.8", "2.9", "8.2", "8.7", "8.8")


@dataclass
class Binding:
    """What a rig needs per frame, computed once per face and scheme."""

    point_names: list[str]              # control points (FPs and extra points), row order of dP
    B: np.ndarray                       # (S, P) spline bases of all curves stacked
    curve_slices: dict[str, slice]      # curve name -> its rows of B
    W: dict[str, "object"]              # mesh -> CSR (n_vertices, S)
    zone: dict[str, dict[str, np.ndarray]]  # mesh -> curve -> vertex indices in its zone
    jaw_weight: np.ndarray              # (n_skin,) 0..1
    samples: np.ndarray                 # (S, 3) neutral sample positions
    imprint: dict[str, np.ndarray] = field(default_factory=dict)  # curve -> (M,) imprint vertices


def edge_graph(V: np.ndarray, F: np.ndarray):
    """Symmetric CSR adjacency of a triangle mesh weighted by edge length."""
    import scipy.sparse as sp
    e = np.concatenate([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]])
    e = np.sort(e, axis=1)
    e = np.unique(e, axis=0)
    e = e[e[:, 0] != e[:, 1]]
    w = np.linalg.norm(V[e[:, 0]].astype(float) - V[e[:, 1]], axis=1)
    w = np.maximum(w, 1e-12)   # coincident vertices stay connected (0 would drop the edge)
    n = len(V)
    g = sp.coo_matrix((np.concatenate([w, w]), (np.concatenate([e[:, 0], e[:, 1]]),
                                                np.concatenate([e[:, 1], e[:, 0]]))), shape=(n, n))
    return g.tocsr()


def weights_of(curve: Curve, D: np.ndarray, scheme: str) -> tuple[np.ndarray, np.ndarray]:
    """(numerator, w_b) per vertex-curve entry at zone distances ``D``.

    extended: numerator = w_f w_b w_o; basic (the seed's): w_b w_o. For basic the caller
    divides by the sum of w_b over the curves reaching the vertex; for extended it divides
    by the sum of the numerators and scales by 1 - prod(1 - w_f w_o) (``_zones``).
    """
    r = curve.radius
    x = np.clip(D / r, 0.0, 1.0)
    wb = 0.5 * (np.cos(np.pi * x) + 1.0)
    if curve.weight == "cos2":
        wb = wb * wb
    wo = (1.0 + np.exp(-curve.c2)) / (1.0 + np.exp(curve.c1 * x - curve.c2))  # w_o(0) = 1
    if scheme == "extended":
        wf = 0.5 * (np.cos(np.pi * x) + 1.0)
        return wf * wb * wo, wb
    return wb * wo, wb


def _points_of(face: Face, name: str) -> np.ndarray:
    if name in face.feature_points:
        return np.asarray(face.feature_points[name], float)
    mesh, vi, _ = face.extra_points[name]
    return face.meshes[mesh][0][vi].astype(float)


def _vertex_of(face: Face, name: str) -> int | None:
    if name in face.fp_vertex:
        return face.fp_vertex[name][1]
    if name in face.extra_points:
        return face.extra_points[name][1]
    return None


def _imprint(V, graph, curve: Curve, P: np.ndarray, knot_v: list, samples: np.ndarray):
    """Imprint vertex per sample (see the module docstring)."""
    from scipy.sparse.csgraph import dijkstra
    from scipy.spatial import cKDTree
    M = len(samples)
    tree = cKDTree(V)
    k = min(8, len(V))
    dist, cand = tree.query(samples, k=k)
    dist = np.atleast_2d(dist).reshape(M, k)
    cand = np.atleast_2d(cand).reshape(M, k)
    # knot parameter positions and each sample's segment
    n = len(P)
    if n == 1:
        imp = cand[:, 0].copy()
        if knot_v[0] is not None:
            imp[:] = knot_v[0]
        return imp
    t = chord_parameter(P, curve.closed)
    ts, seg = sample_parameters(P, curve.closed, curve.samples)
    known = [v for v in knot_v if v is not None]
    score = dist.copy()
    if known:
        G = dijkstra(graph, directed=False, indices=np.array(known), limit=4 * curve.radius)
        G = np.where(np.isfinite(G), G, 4 * curve.radius)
        rows = {}
        j = 0
        for i, v in enumerate(knot_v):
            if v is not None:
                rows[i] = j
                j += 1
        for s in range(M):
            a, b = seg[s], (seg[s] + 1) % n
            g = [G[rows[i], cand[s]] for i in (a, b) if i in rows]
            if g:
                # summed over both knots: a knot the two lips share (a mouth corner) is as near
                # to either lip's vertex, so only the segment's other knot tells the lips apart
                score[s] += 0.02 * np.sum(g, axis=0)
    imp = cand[np.arange(M), np.argmin(score, axis=1)]
    # a sample on a control point imprints that point's own vertex
    for i, v in enumerate(knot_v):
        if v is None:
            continue
        ti = t[i]
        hit = np.where(np.abs(ts - ti) < 1e-12 * max(t[-1], 1e-12))[0]
        imp[hit] = v
    return imp


def _zones(face: Face, mesh: str, curves: list[Curve], offsets: dict, samples_all: np.ndarray, scheme: str):
    import scipy.sparse as sp
    from scipy.sparse.csgraph import dijkstra
    V, F = face.meshes[mesh]
    V = V.astype(float)
    graph = edge_graph(V, F)
    rows, cols, num, wbs, curve_id = [], [], [], [], []
    zone = {}
    imprints = {}
    for ci, c in enumerate(curves):
        P = np.array([_points_of(face, p) for p in c.points])
        knot_v = [_vertex_of(face, p) for p in c.points]
        sl = offsets[c.name]
        S = samples_all[sl]
        imp = _imprint(V, graph, c, P, knot_v, S)
        imprints[c.name] = np.asarray(imp, np.int64)
        d_imp = np.linalg.norm(V[imp] - S, axis=1)
        # a vertex claimed by several samples keeps the nearest one; exact ties (mirror-image
        # samples claiming a midline vertex) share it equally, so symmetry survives
        src_vertex = np.unique(imp)
        pos = np.searchsorted(src_vertex, imp)
        best = np.full(len(src_vertex), np.inf)
        np.minimum.at(best, pos, d_imp)
        tol = 1e-9 * max(float(np.ptp(V, axis=0).max()), 1e-12)
        claim = np.where(d_imp <= best[pos] + tol)[0]
        claim = claim[np.argsort(pos[claim], kind="stable")]
        cpos = pos[claim]
        counts = np.bincount(cpos, minlength=len(src_vertex))
        starts = np.concatenate([[0], np.cumsum(counts)[:-1]])
        dist, pred, src = dijkstra(graph, directed=False, indices=src_vertex, limit=c.radius,
                                   min_only=True, return_predecessors=True)
        reached = np.where(np.isfinite(dist) & (dist < c.radius) & (src >= 0))[0]
        rsrc = src[reached]
        rshare = np.ones(len(reached))
        # geodesic ties between different imprints (a midline vertex between mirror-image
        # samples): share the vertex between both, again so symmetry survives
        gc = graph.tocoo()
        u, v, w = gc.row, gc.col, gc.data
        ok = np.isfinite(dist[u]) & np.isfinite(dist[v]) & (src[u] >= 0) & (src[v] >= 0) & (src[u] != src[v])
        gap = np.full(len(u), np.inf)
        gap[ok] = np.abs(dist[u[ok]] + w[ok] - dist[v[ok]])
        tie = ok & (gap <= tol + 1e-7 * np.where(ok, dist[v], 0)) & (dist[v] < c.radius)
        alt = np.full(len(V), -1)
        if np.any(tie):
            tv, first_tie = np.unique(v[tie], return_index=True)
            alt[tv] = src[u[tie]][first_tie]
            # a vertex reached through a shared vertex is shared too (pointer jumping)
            for _ in range(64):
                p_ = np.where((alt < 0) & (pred >= 0), pred, -1)
                take = (p_ >= 0)
                take[take] &= alt[p_[take]] >= 0
                if not take.any():
                    break
                alt[take] = alt[p_[take]]
            tv = reached[alt[reached] >= 0]
            inv = np.full(len(V), -1)
            inv[reached] = np.arange(len(reached))
            rshare[inv[tv]] = 0.5
            reached = np.concatenate([reached, tv])
            rsrc = np.concatenate([rsrc, alt[tv]])
            rshare = np.concatenate([rshare, np.full(len(tv), 0.5)])
        spos = np.searchsorted(src_vertex, rsrc)
        cnt = counts[spos]
        reached_rep = np.repeat(reached, cnt)
        offs = np.repeat(starts[spos], cnt) + (np.arange(cnt.sum()) - np.repeat(np.cumsum(cnt) - cnt, cnt))
        j = claim[offs]
        share = np.repeat(rshare / cnt, cnt)
        D = dist[reached_rep]
        n_, wb = weights_of(c, D, scheme)
        n_ = n_ * share
        wb = wb * share
        reached = reached_rep
        rows.append(reached)
        cols.append(j + sl.start)
        num.append(n_)
        wbs.append(wb)
        curve_id.append(np.full(len(reached), ci))
        zone[c.name] = np.unique(reached)
    N = len(V)
    S_total = len(samples_all)
    if not rows:
        return sp.csr_matrix((N, S_total), dtype=np.float32), zone, imprints
    rows = np.concatenate(rows)
    cols = np.concatenate(cols)
    num = np.concatenate(num)
    wbs = np.concatenate(wbs)
    if scheme == "extended":
        # Where zones overlap, the blend of the curves' displacements (weights w_f w_b w_o) is
        # scaled by A = 1 - prod_k (1 - w_f w_o)(D_k): 1 on any curve's imprint, w_f w_o
        # where one zone reaches (as DESIGN 8.4), 0 at the zone edges. DESIGN 8.4's own
        # division by sum w_b shrank a vertex near two curves moving alike: the ICT lip
        # corner (outer-lip imprint, 3 mm from the inner-lip corner) moved 71 % of its FAP.
        curve_id = np.concatenate(curve_id)
        a = np.divide(num, wbs, out=np.zeros_like(num), where=wbs > 0)   # w_f w_o per entry
        key = rows * len(curves) + curve_id
        uk, inv = np.unique(key, return_inverse=True)
        a_vc = np.zeros(len(uk))
        np.maximum.at(a_vc, inv, a)              # per (vertex, curve): tie-shared entries once
        log_q = np.bincount(uk // len(curves), weights=np.log1p(-np.minimum(a_vc, 1.0 - 1e-12)),
                            minlength=N)
        A = 1.0 - np.exp(log_q)
        den = np.bincount(rows, weights=num, minlength=N)
        coef = np.divide(A[rows] * num, den[rows], out=np.zeros_like(num), where=den[rows] > 0)
    else:
        den = np.bincount(rows, weights=wbs, minlength=N)
        coef = np.divide(num, den[rows], out=np.zeros_like(num), where=den[rows] > 0)
    keep = coef > 0
    W = sp.csr_matrix((coef[keep].astype(np.float32), (rows[keep], cols[keep])), shape=(N, S_total),
                      dtype=np.float32)
    W.sum_duplicates()
    return W, zone, imprints


def jaw_weights(face: Face, transfer: dict[str, float] | None = None) -> np.ndarray:
    """Per skin vertex share of the jaw's motion (module docstring).

    ``transfer``: per lower-lip FP, the fraction of a uniform curve displacement that
    reaches its vertex (the row sum of ``W``; below 1 where zones overlap). The jaw
    drags those points by ``lower_lip_share x transfer`` of the chin's motion, so a
    producer that cancels the drag with the lower-lip FAPs (DESIGN §4) closes the lips.
    """
    from scipy.sparse.csgraph import dijkstra
    jaw = face.jaw
    skin = jaw["skin"]
    V, F = face.meshes[skin]
    V = V.astype(float)
    n = len(V)
    jp = [p for p in jaw["jaw_points"] if face.fp_vertex.get(p, (None,))[0] == skin]
    fp_ = [p for p in jaw["fixed_points"] if face.fp_vertex.get(p, (None,))[0] == skin]
    if "2.1" in face.fp_vertex and face.fp_vertex["2.1"][0] == skin and "2.1" not in jp:
        jp = ["2.1", *jp]
    if not jp:
        return np.zeros(n)
    # lever arm: vertical motion of a point under a small jaw rotation, relative to 2.1
    piv = np.asarray(jaw["pivot"])
    axis = np.asarray(jaw["axis"])

    r_chin = np.asarray(face.feature_points["2.1"]) - piv
    # a typical speech opening: the chin down by what the FAP mapping sends for jaw = 1
    # (JAW_OPEN_FAPU = 700 FAP units of MNS; "0.7 MNS0" = 716.8 was that number misread)
    d_ref = JAW_OPEN_FAPU * face.fapu["MNS"]
    th = 0.0
    for _ in range(30):
        R = rotation(axis, th)
        f = (R @ r_chin - r_chin)[1] + d_ref
        dR = np.cross(axis, R @ r_chin)[1]
        if abs(dR) < 1e-15:
            break
        th -= f / dR
    R_ref = rotation(axis, th)

    def dy(p):
        r = np.asarray(p) - piv
        return float(-(R_ref @ r - r)[1])
    chin = dy(face.feature_points["2.1"])
    share = float(jaw.get("lower_lip_share", 0.8))
    target = {}
    for p in jp:
        if p in _LOWER_LIP_POINTS and abs(chin) > 0:
            lever = dy(face.feature_points[p]) / chin
            k = (transfer or {}).get(p, 1.0)
            target[p] = min(1.0, share * k / lever) if lever > 0 else 1.0
        else:
            target[p] = 1.0
    for p in fp_:
        target[p] = 0.0
    names = list(target)
    idx = np.array([face.fp_vertex[p][1] for p in names])
    vals = np.array([target[p] for p in names])
    graph = edge_graph(V, F)
    G = dijkstra(graph, directed=False, indices=idx)
    G = np.where(np.isfinite(G), G, 1e9)
    inv = 1.0 / np.maximum(G, 1e-9) ** 2
    w = (inv * vals[:, None]).sum(0) / inv.sum(0)
    w[idx] = vals
    # the inner-lip corners (2.4/2.5, when neither list names them) move with a share of the
    # lower lip's drag (``corner_share``, default 0.5: between the fixed upper lip and the
    # dragged lower one), blended in locally (up to 0.9 x the geodesic distance to the nearest
    # other anchor, so every anchor keeps its value): the opening tapers into the corners
    # instead of ending square
    lower = [target[p] for p in ("2.3", "2.8", "2.9") if p in target]
    corner_share = jaw.get("corner_share", 0.5)
    corners = [face.fp_vertex[p][1] for p in ("2.4", "2.5")
               if p not in target and face.fp_vertex.get(p, (None,))[0] == skin]
    if lower and corner_share is not None and corners:
        Gc = dijkstra(graph, directed=False, indices=corners)
        Gc = np.where(np.isfinite(Gc), Gc, 1e9).min(0)
        rc = 0.9 * float(Gc[idx].min())
        if rc > 0:
            g = np.clip(1.0 - Gc / rc, 0.0, 1.0)
            g = g * g * (3 - 2 * g)
            w = w + (float(corner_share) * float(np.mean(lower)) - w) * g
    radius = jaw.get("radius")
    if radius is None:
        radius = 0.6 * (face.feature_points["9.15"][1] - face.feature_points["2.1"][1]) * 2 \
            if "9.15" in face.feature_points else np.inf
    dj = G[[i for i, p in enumerate(names) if target[p] > 0]].min(0)
    fade = np.clip((radius - dj) / (0.5 * radius), 0, 1)
    w = w * fade * fade * (3 - 2 * fade)
    return np.clip(w, 0, 1)


def bind(face: Face, scheme: str = "extended", cache_dir: str | Path | None = None) -> Binding:
    """Bind *face* for *scheme* ("extended" or "basic"); cached under *cache_dir* when given."""
    if scheme not in SCHEMES:
        from fapstream.errors import ConfigError
        raise ConfigError(f"unknown deformation scheme {scheme!r}; known: {', '.join(SCHEMES)}")
    cache_file = None
    if cache_dir is not None:
        cache_file = Path(cache_dir) / f"rig-{face.content_hash()[:32]}-{scheme}-v{_CACHE_VERSION}.npz"
        if cache_file.is_file():
            try:
                return _load_cache(cache_file, face)
            except (OSError, KeyError, ValueError) as e:
                log.warning("ignoring unreadable rig cache %s: %s", cache_file, e)
    names: list[str] = []
    for c in face.curves:
        for p in c.points:
            if p not in names:
                names.append(p)
    for ename, (_, _, follow) in face.extra_points.items():
        for p in follow:
            if p not in names:
                names.append(p)
    blocks, offsets, S_pos = [], {}, []
    start = 0
    col = {p: i for i, p in enumerate(names)}
    for c in face.curves:
        P = np.array([_points_of(face, p) for p in c.points])
        Bc = spline_basis(P, c.closed, c.samples if len(c.points) > 1 else 1)
        full = np.zeros((Bc.shape[0], len(names)))
        for i, p in enumerate(c.points):
            full[:, col[p]] += Bc[:, i]
        blocks.append(full)
        offsets[c.name] = slice(start, start + Bc.shape[0])
        S_pos.append(Bc @ P)
        start += Bc.shape[0]
    B = np.vstack(blocks) if blocks else np.zeros((0, len(names)))
    samples = np.vstack(S_pos) if S_pos else np.zeros((0, 3))
    W, zone, imprint = {}, {}, {}
    for mesh in face.meshes:
        cs = [c for c in face.curves if c.mesh == mesh]
        if cs:
            W[mesh], zone[mesh], imp = _zones(face, mesh, cs, offsets, samples, scheme)
            imprint.update(imp)
    skin = face.jaw["skin"]
    transfer = {}
    if skin in W:
        rs = np.asarray(W[skin].sum(axis=1)).ravel()
        transfer = {p: float(rs[face.fp_vertex[p][1]]) for p in _LOWER_LIP_POINTS
                    if face.fp_vertex.get(p, (None,))[0] == skin and rs[face.fp_vertex[p][1]] > 0}
    jw = jaw_weights(face, transfer)
    b = Binding(point_names=names, B=B, curve_slices=offsets, W=W, zone=zone, jaw_weight=jw,
                samples=samples, imprint=imprint)
    if cache_file is not None:
        try:
            _save_cache(cache_file, b)
        except OSError as e:
            log.warning("cannot write rig cache %s: %s", cache_file, e)
    return b


def _save_cache(path: Path, b: Binding) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    arrs = {"names": np.array(b.point_names), "B": b.B, "samples": b.samples, "jaw": b.jaw_weight,
            "slice_names": np.array(list(b.curve_slices)),
            "slice_bounds": np.array([[s.start, s.stop] for s in b.curve_slices.values()], dtype=np.int64)}
    for m, W in b.W.items():
        arrs[f"W/{m}/data"], arrs[f"W/{m}/indices"], arrs[f"W/{m}/indptr"] = W.data, W.indices, W.indptr
        arrs[f"W/{m}/shape"] = np.array(W.shape)
        for c, z in b.zone[m].items():
            arrs[f"Z/{m}/{c}"] = z
    for c, imp in b.imprint.items():
        arrs[f"I/{c}"] = imp
    tmp = path.with_suffix(".tmp.npz")
    np.savez(tmp, **arrs)
    tmp.replace(path)


def _load_cache(path: Path, face: Face) -> Binding:
    import scipy.sparse as sp
    z = np.load(path, allow_pickle=False)
    W, zone, imprint = {}, {}, {}
    for key in z.files:
        if key.startswith("W/") and key.endswith("/data"):
            m = key[2:-5]
            W[m] = sp.csr_matrix((z[f"W/{m}/data"], z[f"W/{m}/indices"], z[f"W/{m}/indptr"]),
                                 shape=tuple(z[f"W/{m}/shape"]))
        elif key.startswith("Z/"):
            _, m, c = key.split("/", 2)
            zone.setdefault(m, {})[c] = z[key]
        elif key.startswith("I/"):
            imprint[key[2:]] = z[key]
    slices = {str(k): slice(int(a), int(b)) for k, (a, b) in zip(z["slice_names"], z["slice_bounds"])}
    return Binding(point_names=[str(s) for s in z["names"]], B=z["B"], curve_slices=slices, W=W,
                   zone=zone, jaw_weight=z["jaw"], samples=z["samples"], imprint=imprint)
