"""A picture of a face made animatable: mesh, FAP driver, pose offset and the warp.

``CartoonFace(image, annotation)`` builds, once:

1. **Feature points and FAPU** from the annotation (``Annotation.feature_points``)
   with the picture's own mouth opening removed (see 3).
2. **Mesh**: a Delaunay triangulation (scipy) of the annotated points, a frame
   of border points, static anchors around the face and around the
   mouth-and-chin box, and a grid of free points inside the face. Triangles
   whose corners all lie on the inner lip contours and whose centre lies inside
   the mouth opening form the **mouth hole**: their pixels show the drawn
   cavity (dark interior, upper and lower teeth strips, tongue) instead of the
   warped picture.
3. **Pose offset**: the picture's lips may be apart (a smile showing teeth).
   The closed neutral mouth puts each pair of inner-lip points at a contact
   point ``LIP_CONTACT_SHARE`` of the way from the upper to the lower lip; the
   picture's own opening is stored as a FAP vector ``pose`` (FAPs 4, 5, 8-11 and
   their outer-lip copies 51, 52, 55-58), so FAP values are applied relative to
   a closed neutral mouth and a frame equal to ``pose`` reproduces the picture.
4. **Driver**: every vertex displacement is linear in the 68 FAP values
   (``FAP x FAPU x direction``, spread along the lip contours by a natural
   cubic spline through the feature points, the jaw carrying the lower lip and chin), then
   a harmonic interpolation (a Laplace solve over the mesh, baked into one
   matrix) spreads the motion of the driven vertices to the free ones.

Per frame (``render(fap)``) only the triangles that move are re-rasterised
(vectorised, no Python loop per triangle) and every pixel inside them is
mapped back to the picture by its triangle's affine map (piecewise-affine
warp) and sampled bilinearly. Head rotation (FAPs 48-50) is a 2D similarity
(roll about the neck, yaw and pitch as shifts) applied to the mesh vertices
with a weight that fades from the head to the picture's edge.

What the warp cannot move is made from the picture and drawn on top (issue 13):
**gaze** (23-26, AU) moves the picture's iris disc by the eyeball radius x
sin(angle) inside the current lid opening, the sclera colour filling where it
was; **pupils** (29/30, IRISD) remap the pupil's radius inside the iris;
**cheeks**: puff (39/40, ES, outward) and lift (41/42, ENS) drive rings of mesh
points in an ellipse about each cheek's outline point (``Annotation.cheek_points``),
stopped before the zone's triangles fold (``puff_limits``); a **thrust tongue**
(45, MW) covers the lower teeth and, past the lips and with the mouth open,
hangs over the lower lip; 43 shifts it sideways. Iris, pupil and eyeball sizes
are human proportions of the eye's width (a picture does not say them).

Depth FAPs: 16/17 (lip push) narrow the mouth a little (rounded lips look
narrower from the front). Ignored (``IGNORED_FAPS``): depth-only jaw and
eyeball thrust (14, 27, 28), the chin boss (18), tongue roll (47: its U shape
faces the palate, unseen from the front), nose and ears (61-68: the picture
has no separate nose wings or ears to move).

Next: ``fapstream.renderers.cartoon2d.consumer`` (the stream consumer).
"""
from __future__ import annotations

import math
import struct
from dataclasses import dataclass
from types import SimpleNamespace
from typing import Mapping

import numpy as np

from fapstream.consumers.values import LIP_TWINS
from fapstream.errors import ConfigError
from fapstream.fap import FAPS, N_FAPS, compute_fapu
from fapstream.frames import JAW_AT_LOWER_LIP, JAW_OPEN_FAPU

from .annotation import LIP_KNOTS, Annotation, contour_at

__all__ = ["CartoonFace", "Cavity", "LIP_CONTACT_SHARE", "JAW_LIP_SHARE", "JAW1_FAP3",
           "IGNORED_FAPS", "rasterize", "sample_bilinear", "INNER_TO_OUTER"]

# Where closed lips meet, as a share of the picture's inner-lip gap measured from
# the upper lip: the lower lip travels further (it rides on the jaw), so the
# contact point sits nearer the upper lip.
LIP_CONTACT_SHARE = 0.35
# How far the lower lip follows the jaw (FAP 3 moves 2.1 by value x MNS): the
# producer's mapping assumes the middle of the lower lip rides JAW_AT_LOWER_LIP of
# the chin's travel and cancels that inside the lower-lip FAPs (90 % of it at the
# lm/rm points), so we use the same shares, or lip_open = 0 would not close the
# lips here. The corners, tied to the cheeks, follow by half.
JAW_LIP_SHARE = {"middle": JAW_AT_LOWER_LIP, "side": 0.9 * JAW_AT_LOWER_LIP,
                 "corner": 0.5 * JAW_AT_LOWER_LIP}
# "jaw = 1" of the producer, as FAP 3 (open_jaw) units.
JAW1_FAP3 = int(JAW_OPEN_FAPU)
# Lip push (FAPs 16/17) seen from the front: 1024 units (one MNS0 forward) pull
# the corners 0.4 MNS0 toward the middle.
PROTRUSION_NARROWING = 0.4
# Inner-lip FAP -> its outer-lip twin (Xface copies inner to outer when only one
# set is driven; we copy whichever set is missing).
INNER_TO_OUTER = LIP_TWINS  # inner-lip FAP -> outer twin: the consumer kit's one table
# depth-only (jaw thrust 14, eyeball thrust 27/28), the chin boss (18), tongue roll (47),
# nose (61-64) and ears (65-68): nothing a front view of a flat picture can show
IGNORED_FAPS = (14, 18, 27, 28, 47, 61, 62, 63, 64, 65, 66, 67, 68)
# Eyeball proportions as shares of the eye's width (corner to corner), from an adult
# eye: an iris ~11.7 mm across in an opening ~30 mm wide, an eyeball of radius ~12 mm;
# the pupil at rest ~45 % of the iris radius (the default drawing has 7 px of 15).
_IRIS_RADIUS_EW = 0.21
_EYEBALL_RADIUS_EW = 0.40
_PUPIL_RADIUS_IRIS = 0.45
# Cheek zones (puff 39/40, lift 41/42): an ellipse about the cheek's outline point,
# reaching _CHEEK_OUT_MW outward (into the background the puff pushes back) and inward
# up to the mouth box; a puff or lift stops at _CHEEK_MAX_SHARE of the zone's radius
# in that direction, below where its triangles would fold over.
_CHEEK_OUT_MW = 0.55
_CHEEK_UP_MW = 0.6
_CHEEK_MAX_SHARE = 0.5
_CHEEK_RINGS = ((0.0, 1), (1 / 3, 8), (2 / 3, 12), (1.0, 16))  # (rho, points): the last is static
# Tongue thrust (FAP 45, MW): at _TONGUE_OUT_MW x MW0 the tip is fully out; past
# _TONGUE_LIPS_SHARE of that it passes the lips and hangs over the lower lip, at most
# _TONGUE_HANG_MW x MW0 below its inner edge. Its width: 2 x _TONGUE_HALF_MW x MW0.
_TONGUE_OUT_MW = 0.3
_TONGUE_LIPS_SHARE = 0.4
_TONGUE_HANG_MW = 0.28
_TONGUE_HALF_MW = 0.2
# Blink weights of the three lid points (quarter, middle, quarter): a parabola.
_LID_WEIGHTS = (0.75, 1.0, 0.75)
# Head rotation as a 2D similarity: features sit this many ES0 in front of the
# neck axis, so a yaw of a radians shifts them by that radius x sin(a).
_HEAD_RADIUS_ES = 0.9
_EPS_PX = 1e-4  # a vertex that moved less than this counts as static
# Head turns resample through the piecewise-affine map evaluated at the corners of tiles
# this many pixels wide (bilinear inside a tile): away from the lips and lids the map
# is a similarity faded to the identity, smooth at this scale (tests/cartoon measure it).
TURN_TILE_PX = 8
# Where the tiles' bilinear map is this far off the exact map at a tile's centre or an
# edge midpoint (pixels), the tile is resampled as four half-size tiles; farther still,
# the pixels of the triangles speech moved there are warped exactly (see _render_turned).
_SUB_TOL_PX = 0.25
_EXACT_TOL_PX = 0.5


@dataclass(frozen=True)
class Cavity:
    """Colours and proportions of the drawn mouth interior (RGB 0..255, lengths in MNS0)."""

    dark: tuple[int, int, int] = (96, 34, 42)
    throat: tuple[int, int, int] = (34, 8, 14)
    teeth: tuple[int, int, int] = (240, 236, 224)
    tongue: tuple[int, int, int] = (196, 82, 92)
    upper_teeth_edge: float = 0.10   # below the contact line
    lower_teeth_edge: float = 0.14   # below the contact line, riding on the jaw (overbite)
    tongue_top: float = 0.06         # tongue surface below the contact line at rest (+ 0.85 jaw)
    teeth_span: tuple[float, float] = (0.14, 0.86)  # of the mouth width (u)


def sample_bilinear(img: np.ndarray, xs: np.ndarray, ys: np.ndarray) -> np.ndarray:
    """Bilinear samples of an (H, W, C) uint8 image at float pixel coordinates (clamped)."""
    h, w = img.shape[:2]
    xs = np.clip(xs, 0.0, w - 1.0)
    ys = np.clip(ys, 0.0, h - 1.0)
    x0 = np.minimum(xs.astype(np.int32), w - 2)
    y0 = np.minimum(ys.astype(np.int32), h - 2)
    fx = (xs - x0).astype(np.float32)[:, None]
    fy = (ys - y0).astype(np.float32)[:, None]
    flat = img.reshape(-1, img.shape[2])
    i00 = y0 * w + x0
    a = np.take(flat, i00, axis=0).astype(np.float32)
    b = np.take(flat, i00 + 1, axis=0).astype(np.float32)
    c = np.take(flat, i00 + w, axis=0).astype(np.float32)
    d = np.take(flat, i00 + (w + 1), axis=0).astype(np.float32)
    top = a + (b - a) * fx
    top += ((c + (d - c) * fx) - top) * fy
    top += 0.5
    return top.astype(np.uint8)


def rasterize(tri_xy: np.ndarray, ids: np.ndarray, shape: tuple[int, int],
              out: np.ndarray) -> None:
    """Write ``ids[t]`` into ``out`` (flat, H*W) at every pixel centre inside triangle t.

    Vectorised scanline conversion: for every (triangle, pixel row) pair the row's
    span is cut from the triangle's edges, and the spans are expanded into pixel
    indices with one ``np.repeat``; no Python loop per triangle or pixel. Pixels
    are written in triangle order (later triangles win shared edges); degenerate
    triangles (area < 1e-9 px²) are skipped.
    """
    h, w = shape
    p0, p1, p2 = tri_xy[:, 0], tri_xy[:, 1], tri_xy[:, 2]
    area = (p1[:, 0] - p0[:, 0]) * (p2[:, 1] - p0[:, 1]) - (p1[:, 1] - p0[:, 1]) * (p2[:, 0] - p0[:, 0])
    keep = np.abs(area) > 1e-9
    if not np.any(keep):
        return
    tri_xy, ids = tri_xy[keep], ids[keep]
    ys = tri_xy[:, :, 1]
    eps = 1e-7
    y_lo = np.clip(np.ceil(ys.min(axis=1) - eps), 0, h - 1).astype(np.int64)
    y_hi = np.clip(np.floor(ys.max(axis=1) + eps), 0, h - 1).astype(np.int64)
    nrows = np.maximum(y_hi - y_lo + 1, 0)
    which = np.repeat(np.arange(len(ids)), nrows)
    if which.size == 0:
        return
    row = (np.arange(which.size) - np.repeat(np.cumsum(nrows) - nrows, nrows) + y_lo[which]).astype(np.float64)
    t = tri_xy[which]
    xl = np.full(which.size, np.inf)
    xr = np.full(which.size, -np.inf)
    for a, b in ((0, 1), (1, 2), (2, 0)):
        xa, ya, xb, yb = t[:, a, 0], t[:, a, 1], t[:, b, 0], t[:, b, 1]
        lo, hi = np.minimum(ya, yb), np.maximum(ya, yb)
        spans = (row >= lo - eps) & (row <= hi + eps)
        dy = yb - ya
        with np.errstate(divide="ignore", invalid="ignore"):
            x = np.where(np.abs(dy) > 1e-12, xa + (row - ya) * (xb - xa) / dy, np.minimum(xa, xb))
        x_lo = np.where(np.abs(dy) > 1e-12, x, np.minimum(xa, xb))
        x_hi = np.where(np.abs(dy) > 1e-12, x, np.maximum(xa, xb))
        xl = np.where(spans, np.minimum(xl, x_lo), xl)
        xr = np.where(spans, np.maximum(xr, x_hi), xr)
    x0 = np.clip(np.ceil(xl - eps), 0, w - 1)
    x1 = np.clip(np.floor(xr + eps), -1, w - 1)
    ok = np.isfinite(xl) & (x1 >= x0)
    x0, x1, row, which = x0[ok].astype(np.int64), x1[ok].astype(np.int64), row[ok].astype(np.int64), which[ok]
    n = x1 - x0 + 1
    start = row * w + x0
    pix = np.repeat(start - (np.cumsum(n) - n), n) + np.arange(int(n.sum()))
    out[pix] = np.repeat(ids[which], n)


def _point_in_polygon(pts: np.ndarray, poly: np.ndarray) -> np.ndarray:
    """Even-odd rule for (n, 2) points in a closed polygon (m, 2)."""
    x, y = pts[:, 0][:, None], pts[:, 1][:, None]
    xa, ya = poly[:, 0][None, :], poly[:, 1][None, :]
    xb, yb = np.roll(poly[:, 0], -1)[None, :], np.roll(poly[:, 1], -1)[None, :]
    crosses = (ya > y) != (yb > y)
    with np.errstate(divide="ignore", invalid="ignore"):
        xi = xa + (y - ya) * (xb - xa) / (yb - ya)
    return (np.sum(crosses & (x < xi), axis=1) % 2) == 1


def _hat_weights(u: float, knots: tuple[float, ...]) -> np.ndarray:
    """Piecewise-linear (hat) weights of parameter *u* over sorted *knots*."""
    w = np.zeros(len(knots))
    for k in range(len(knots) - 1):
        a, b = knots[k], knots[k + 1]
        if a <= u <= b:
            t = (u - a) / (b - a)
            w[k], w[k + 1] = 1 - t, t
            break
    return w


def _spline_weights(u: float, knots: tuple[float, ...]) -> np.ndarray:
    """Weights of *u* over *knots* for a natural cubic spline through the knot values:
    the lips bend smoothly between their feature points instead of in straight pieces."""
    from scipy.interpolate import CubicSpline

    basis = CubicSpline(np.asarray(knots), np.eye(len(knots)), bc_type="natural")
    w = basis(float(np.clip(u, knots[0], knots[-1])))
    w[np.abs(w) < 1e-12] = 0.0
    return w


def _dir2d(number: int) -> np.ndarray | None:
    """Image-plane direction (x right, y down) of a FAP's positive motion, or None for depth."""
    v = FAPS[number - 1].vector
    if v is None or (v[0] == 0 and v[1] == 0):
        return None
    return np.array([v[0], -v[1]])  # +x face's left = image right; +y up = image up


class CartoonFace:
    """An image plus its annotation, ready to render FAP frames.

    Parameters
    ----------
    image : (H, W, 3) or (H, W, 4) uint8 picture (alpha is dropped).
    annotation : the validated ``Annotation`` (its ``size`` must match the image).
    cavity : colours and proportions of the drawn mouth interior.
    grid_spacing_mw : spacing of the free mesh points, in mouth widths (MW0).

    Attributes
    ----------
    pose : (68,) FAP vector (whole units) of the picture's own mouth opening.
    fapu : dict of FAPU in pixels (MW, MNS, ENS, ES, IRISD) and AU (radians).
    feature_points : neutral (closed-mouth) MPEG-4 feature points, pixels, y down.
    vertices, triangles, hole : the mesh (picture positions), (T, 3) ints, (T,) bool.
    mouth_box : (x0, y0, x1, y1) pixels: everything the jaw and lips move lies inside
        (half a mouth width beside the outer corners, from the bottom of the nose,
        FP 9.15, to one MNS0 below the chin, FP 2.1).
    last_cavity : flat pixel indices (y * W + x) the last ``render`` drew as mouth cavity.
    """

    def __init__(self, image: np.ndarray, annotation: Annotation, *, cavity: Cavity | None = None,
                 grid_spacing_mw: float = 0.22) -> None:
        image = np.asarray(image)
        if image.dtype != np.uint8 or image.ndim != 3 or image.shape[2] not in (3, 4):
            raise ConfigError(f"image must be (H, W, 3|4) uint8, got {image.dtype} {image.shape}")
        h, w = image.shape[:2]
        if (w, h) != tuple(annotation.size):
            raise ConfigError(f"annotation size {list(annotation.size)} does not match the "
                              f"{w}x{h} image")
        self.image = np.ascontiguousarray(image[:, :, :3])
        self.annotation = annotation
        self.cavity = cavity or Cavity()
        self.shape = (h, w)
        # the build steps share their intermediate results through one namespace
        st = SimpleNamespace(annotation=annotation, m=annotation.mouth, w=w, h=h,
                            grid_spacing_mw=grid_spacing_mw)
        self._feature_vertices(st)
        self._neutral_geometry(st)
        self._anchors_and_free_points(st)
        self._triangulate(st)
        self._driver_matrix(st)
        self._pose_offset(st)
        self._bake_harmonic(st)
        self._rest_raster(st)
        self._eyeballs(st)

    def _feature_vertices(self, st: SimpleNamespace) -> None:
        """The annotated contours, eyelids, brows, nose and chin as the first mesh vertices."""
        annotation, m = st.annotation, st.m
        verts: list[np.ndarray] = []

        def add(p: np.ndarray) -> int:
            verts.append(np.asarray(p, dtype=np.float64))
            return len(verts) - 1

        contour_idx: dict[str, list[int]] = {}
        ou = [add(p) for p in m["outer_upper"]]
        ol = [ou[0]] + [add(p) for p in m["outer_lower"][1:-1]] + [ou[-1]]
        iu = [add(p) for p in m["inner_upper"]]
        il = [iu[0]] + [add(p) for p in m["inner_lower"][1:-1]] + [iu[-1]]
        contour_idx = {"outer_upper": ou, "outer_lower": ol, "inner_upper": iu, "inner_lower": il}
        self._contours = {k: np.array(v) for k, v in contour_idx.items()}

        eye_lids: dict[str, dict[str, list[int]]] = {}
        for side in ("right", "left"):
            e = annotation.eyes[side]
            corner_a, corner_b = (e["outer"], e["inner"]) if side == "right" else (e["inner"], e["outer"])
            ia, ib = add(corner_a), add(corner_b)
            lids = {}
            for lid in ("upper", "lower"):
                mid = e[lid]
                base_mid = 0.5 * (corner_a + corner_b)
                bulge = mid - base_mid
                q1 = corner_a + 0.25 * (corner_b - corner_a) + 0.75 * bulge
                q3 = corner_a + 0.75 * (corner_b - corner_a) + 0.75 * bulge
                lids[lid] = [add(q1), add(mid), add(q3)]
            lids["corners"] = [ia, ib]
            # the lash line: a row above the upper lid that closes with it
            lid_h = float(e["lower"][1] - e["upper"][1])
            lids["lash"] = [add(verts[i] + np.array([0.0, -0.3 * lid_h])) for i in lids["upper"]]
            # the lid crease: a row above that follows the lid by half, so the lid skin
            # stretches evenly over the closing eye (with the lash row: regular quads)
            # (kept below the brow's band: eyes close under the brows in some faces)
            b = annotation.brows[side]
            b = b[np.argsort(b[:, 0])]
            thick = 0.12 * float(np.linalg.norm(b[0] - b[-1]))
            lids["crease"] = []
            for i in lids["upper"]:
                x, y = verts[i]
                floor_y = float(np.interp(x, b[:, 0], b[:, 1])) + thick
                cy = max(y - 0.9 * lid_h, floor_y + 0.45 * (y - floor_y))
                lids["crease"].append(add(np.array([x, cy])))
            eye_lids[side] = lids
        # each brow: its three points, the midpoints between them and a band above
        # and below, all moved by the brow FAPs with hat weights (the stroke stays whole)
        brow_pts: dict[str, list[tuple[int, tuple[float, float, float]]]] = {}
        for side in ("right", "left"):
            b = annotation.brows[side]
            thick = 0.12 * float(np.linalg.norm(b[0] - b[2]))
            rows = []
            for u in (0.0, 0.25, 0.5, 0.75, 1.0):
                wk = _hat_weights(u, (0.0, 0.5, 1.0))
                p = wk[0] * b[0] + wk[1] * b[1] + wk[2] * b[2]
                for off in (0.0, -thick, thick):
                    rows.append((add(p + np.array([0.0, off])), tuple(wk)))
            brow_pts[side] = rows
        nose_idx = [add(annotation.nose_bottom)]
        if annotation.nose_tip is not None:
            nose_idx.append(add(annotation.nose_tip))
        chin = annotation.chin_point()
        chin_i = add(chin)
        st.verts, st.contour_idx, st.ou, st.iu, st.eye_lids, st.brow_pts, st.chin, st.chin_i = (
            verts, contour_idx, ou, iu, eye_lids, brow_pts, chin, chin_i)

    def _neutral_geometry(self, st: SimpleNamespace) -> None:
        """The closed-mouth feature points (inner lips in contact) and the FAPU they give."""
        annotation, m = st.annotation, st.m
        s = LIP_CONTACT_SHARE
        up, lo = m["inner_upper"], m["inner_lower"]
        contact = up + s * (lo - up)
        fp_pic = annotation.feature_points()
        fp_neutral = dict(fp_pic)
        for name in ("inner_upper", "inner_lower"):
            for u, fp in LIP_KNOTS[name]:
                fp_neutral[fp] = contour_at(contact, u)
        pts3 = {k: (float(v[0]), -float(v[1]), 0.0) for k, v in fp_neutral.items()}
        try:
            self.fapu = compute_fapu(pts3)
        except ValueError as e:
            raise ConfigError(f"annotation gives a bad FAP unit: {e}") from e
        self.feature_points = fp_neutral
        fapu = self.fapu
        mw0, mns0, es0 = fapu["MW"] * 1024, fapu["MNS"] * 1024, fapu["ES"] * 1024
        st.contact, st.mw0, st.mns0, st.es0 = contact, mw0, mns0, es0

    def _anchors_and_free_points(self, st: SimpleNamespace) -> None:
        """Static anchors (border, mouth box, eye cells, head ring) and the free grid."""
        annotation, m, w, h, verts, eye_lids, chin = st.annotation, st.m, st.w, st.h, st.verts, st.eye_lids, st.chin
        fapu, mw0, mns0, es0, grid_spacing_mw = self.fapu, st.mw0, st.mns0, st.es0, st.grid_spacing_mw
        mouth_l = float(m["outer_upper"][0, 0])
        mouth_r = float(m["outer_upper"][-1, 0])
        # The mouth-and-chin box: half a mouth width beside the corners, from the
        # bottom of the nose to one MNS0 below the chin (room for the jaw to drop).
        box = (max(0.0, mouth_l - 0.5 * mw0), float(annotation.nose_bottom[1]),
               min(w - 1.0, mouth_r + 0.5 * mw0), min(h - 1.0, float(chin[1]) + 1.0 * mns0))
        self.mouth_box = box
        spacing = max(3.0, grid_spacing_mw * mw0)
        anchors: list[np.ndarray] = []
        # image border frame (corners included, so the hull is the whole picture)
        nb = 8
        for t in np.linspace(0, 1, nb + 1):
            anchors += [np.array([t * (w - 1), 0.0]), np.array([t * (w - 1), h - 1.0])]
            if 0 < t < 1:
                anchors += [np.array([0.0, t * (h - 1)]), np.array([w - 1.0, t * (h - 1)])]
        # box boundary, dense so that no triangle crosses it
        bx0, by0, bx1, by1 = box
        step = spacing * 0.8
        for x in np.arange(bx0, bx1 + 1e-9, step):
            anchors += [np.array([x, by0]), np.array([x, by1])]
        for y in np.arange(by0 + step, by1 - step * 0.5, step):
            anchors += [np.array([bx0, y]), np.array([bx1, y])]
        anchors += [np.array([bx1, by0]), np.array([bx1, by1])]
        # upper face: an ellipse around eyes and brows, one ENS0 above the brows
        eyes_c = 0.5 * (annotation.eyes["right"]["pupil"] + annotation.eyes["left"]["pupil"])
        brow_top = min(float(annotation.brows[sd][:, 1].min()) for sd in ("right", "left"))
        ens0 = fapu["ENS"] * 1024
        rx, ry = 1.25 * es0, max(eyes_c[1] - brow_top + 0.8 * ens0, 0.6 * ens0)
        n_ell = max(16, int(2 * math.pi * max(rx, ry) / step))
        for a in np.linspace(0, 2 * math.pi, n_ell, endpoint=False):
            p = eyes_c + np.array([rx * math.cos(a), ry * math.sin(a)])
            if p[1] > box[1] - 0.5 * step and box[0] - step < p[0] < box[2] + step:
                continue  # the box boundary takes over below
            anchors.append(p)
        # static cells around each eye and brow (a forehead row, a row under the
        # eyes, the nose bridge, beside the outer corners), so a blink or a brow
        # raise moves its own cell, not the whole upper face
        lid_low = max(float(annotation.eyes[sd]["lower"][1]) for sd in ("right", "left"))
        x_r = float(min(annotation.brows["right"][:, 0].min(), annotation.eyes["right"]["outer"][0]))
        x_l = float(max(annotation.brows["left"][:, 0].max(), annotation.eyes["left"]["outer"][0]))
        span = x_l - x_r
        for x in np.arange(x_r - 0.12 * span, x_l + 0.12 * span + 1e-9, step):
            anchors.append(np.array([x, brow_top - 0.9 * ens0]))
            y_under = min(lid_low + 0.35 * ens0, box[1] - 0.5 * step)
            anchors.append(np.array([x, y_under]))
        for sd, sign in (("right", -1.0), ("left", 1.0)):
            e = annotation.eyes[sd]
            anchors.append(e["outer"] + np.array([sign * 0.12 * span, 0.0]))
        y_eye = float(eyes_c[1])
        for y in np.arange(y_eye, min(lid_low + 0.35 * ens0, box[1] - 0.5 * step), step):
            anchors.append(np.array([float(eyes_c[0]), y]))
        # the head region (head rotation fades out at 1.35 radii): static points on
        # that outer ring keep the background out of the warp when the head turns
        head_c = np.array([eyes_c[0], 0.5 * (brow_top + chin[1])])
        head_r = np.array([1.35 * es0, 0.5 * (chin[1] - brow_top) + 1.2 * ens0])
        n_ring = max(24, int(2 * math.pi * 1.35 * max(head_r) / (3 * step)))
        for a in np.linspace(0, 2 * math.pi, n_ring, endpoint=False):
            anchors.append(head_c + 1.36 * head_r * np.array([math.cos(a), math.sin(a)]))
        zones = self._cheek_zones(annotation, box, step, min(lid_low + 0.35 * ens0, box[1] - 0.5 * step), mw0)
        for z in zones.values():  # the zone's own rings replace the anchors inside it
            anchors = [a for a in anchors if z.rho(a[None])[0] >= 1.0]
        anchors = [a for a in anchors if -1e-9 <= a[0] <= w - 1 + 1e-9 and -1e-9 <= a[1] <= h - 1 + 1e-9]
        base = np.array(verts)
        outer_poly = np.concatenate([m["outer_upper"], m["outer_lower"][::-1][1:-1]])
        for a in anchors:
            if np.min(np.linalg.norm(base - a, axis=1)) > 0.4 * step:
                verts.append(a)
        st.cheek_pts = {}
        for side, z in zones.items():
            cur = np.array(verts)
            pts = []
            for rho, n in _CHEEK_RINGS:
                for a in np.linspace(0, 2 * math.pi, n, endpoint=False) + (0.5 if n > 1 else 0.0):
                    p = z.point(rho, a)
                    if not (0 <= p[0] <= w - 1 and 0 <= p[1] <= h - 1):
                        continue
                    if rho == 1.0 and np.min(np.linalg.norm(cur - p, axis=1)) < 0.3 * step:
                        continue  # an anchor just outside holds this part of the edge
                    verts.append(p)
                    pts.append((len(verts) - 1, 0.5 * (1 + math.cos(math.pi * rho))))
            st.cheek_pts[side] = pts
        self.cheek_zones = {side: z.box() for side, z in zones.items()}
        n_static_end = len(verts)
        # free grid inside the box and inside the upper-face ellipse
        gx = np.arange(0, w, spacing)
        gy = np.arange(0, h, spacing)
        G = np.stack(np.meshgrid(gx, gy), -1).reshape(-1, 2)
        in_box = (G[:, 0] > bx0 + 0.5 * step) & (G[:, 0] < bx1 - 0.5 * step) & \
                 (G[:, 1] > by0 + 0.5 * step) & (G[:, 1] < by1 - 0.5 * step)
        in_ell = ((G[:, 0] - eyes_c[0]) / (rx - 0.5 * step)) ** 2 + \
                 ((G[:, 1] - eyes_c[1]) / (ry - 0.5 * step)) ** 2 < 1
        in_ell &= ~((G[:, 1] > box[1] - step) & (G[:, 0] > box[0] - step) & (G[:, 0] < box[2] + step))
        cand = G[in_box | in_ell]
        cand = cand[~_point_in_polygon(cand, outer_poly)]
        eye_polys = []
        for side in ("right", "left"):
            L = eye_lids[side]
            ring = [L["corners"][0], *L["crease"], L["corners"][1], *L["lower"][::-1]]
            eye_polys.append(np.array([verts[i] for i in ring]))
        for poly in eye_polys:
            cand = cand[~_point_in_polygon(cand, poly)]
        for z in zones.values():
            cand = cand[z.rho(cand) >= 1.0]
        cur = np.array(verts)
        for c in cand:
            if np.min(np.linalg.norm(cur - c, axis=1)) > 0.6 * spacing:
                verts.append(c)
                cur = np.vstack([cur, c])
        V = np.array(verts)
        nv = len(V)
        self.vertices = V
        is_free = np.zeros(nv, dtype=bool)
        is_free[n_static_end:] = True
        st.box, st.n_static_end, st.V, st.nv, st.is_free = box, n_static_end, V, nv, is_free
        st.head_c, st.head_r = head_c, head_r

    def _cheek_zones(self, annotation: Annotation, box: tuple[float, float, float, float],
                     step: float, y_under: float, mw0: float) -> dict[str, "_CheekZone"]:
        """Each cheek's zone: an ellipse about its outline point, kept half a grid step off
        the mouth box (whose edge stays static) and off the row of anchors under the eyes.
        A face with no room for a zone on a side (an outline inside the box) gets none
        there, and its puff and lift are not shown (``puff_limits`` is 0)."""
        zones = {}
        self.puff_limits = np.zeros(N_FAPS)  # |FAP| at which puff / lift stop (units)
        for side, (puff, lift) in (("left", (39, 41)), ("right", (40, 42))):
            c = annotation.cheek_points()[side]
            out_sign = 1.0 if side == "left" else -1.0  # the face's left is image right
            r_in = (c[0] - box[2] if side == "left" else box[0] - c[0]) - 0.5 * step
            r_out = _CHEEK_OUT_MW * mw0
            ry = min(_CHEEK_UP_MW * mw0, c[1] - y_under - 0.5 * step)
            if r_in < 0.6 * step or ry < 0.6 * step:
                continue
            zones[side] = _CheekZone(np.asarray(c, dtype=np.float64), out_sign, r_in, r_out, ry)
            self.puff_limits[puff - 1] = _CHEEK_MAX_SHARE * r_in / self.fapu["ES"]
            self.puff_limits[lift - 1] = _CHEEK_MAX_SHARE * ry / self.fapu["ENS"]
        return zones

    def _triangulate(self, st: SimpleNamespace) -> None:
        """Delaunay triangles with the inner lips held slightly apart; the mouth hole."""
        from scipy.spatial import Delaunay

        V, nv = st.V, st.nv
        topo = V.copy()
        sep = 0.6
        inner_mid_u = self._contours["inner_upper"][1:-1]
        inner_mid_l = self._contours["inner_lower"][1:-1]
        gap = topo[inner_mid_l, 1] - topo[inner_mid_u, 1]
        widen = np.maximum(0.0, sep - gap) * 0.5
        topo[inner_mid_u, 1] -= widen
        topo[inner_mid_l, 1] += widen
        tri = Delaunay(topo).simplices.astype(np.int64)
        a2 = _signed_area(topo[tri])
        tri[a2 < 0] = tri[a2 < 0][:, [0, 2, 1]]
        inner_set = np.zeros(nv, dtype=bool)
        inner_set[self._contours["inner_upper"]] = True
        inner_set[self._contours["inner_lower"]] = True
        topo_poly = np.concatenate([topo[self._contours["inner_upper"]],
                                    topo[self._contours["inner_lower"]][::-1][1:-1]])
        hole = inner_set[tri].all(axis=1) & _point_in_polygon(topo[tri].mean(axis=1), topo_poly)
        # hole triangles are drawn first, so lips win wherever they overlap
        order = np.argsort(~hole, kind="stable")
        self.triangles = tri[order]
        self.hole = hole[order]

    def _driver_matrix(self, st: SimpleNamespace) -> None:
        """Vertex displacement per FAP (px): lips by spline weights, jaw, lids, brows, chin region."""
        annotation, m, fapu, V, nv = st.annotation, st.m, self.fapu, st.V, st.nv
        box, chin, chin_i = st.box, st.chin, st.chin_i
        contour_idx, ou, iu, eye_lids, brow_pts = st.contour_idx, st.ou, st.iu, st.eye_lids, st.brow_pts
        mw0, n_static_end, is_free = st.mw0, st.n_static_end, st.is_free
        Gd = np.zeros((nv, 2, N_FAPS))
        fp_faps: dict[str, list[int]] = {}
        for f in FAPS:
            if f.fp is not None and f.number not in IGNORED_FAPS and _dir2d(f.number) is not None:
                fp_faps.setdefault(f.fp, []).append(f.number)

        def drive(vi: int, fp: str, weight: float) -> None:
            for n in fp_faps.get(fp, ()):
                if n in (3, 15):
                    continue  # jaw: handled below
                Gd[vi, :, n - 1] += weight * _dir2d(n) * fapu[FAPS[n - 1].unit]

        seen: set[int] = set()
        corners = {ou[0], ou[-1], iu[0], iu[-1]}
        x_cr, x_cl = float(V[iu[0], 0]), float(V[iu[-1], 0])
        mouth_cx = 0.5 * (V[ou[0], 0] + V[ou[-1], 0])
        for name, knots in LIP_KNOTS.items():
            idx = contour_idx[name]
            pts = V[idx]
            u_k = tuple(k[0] for k in knots)
            x0, x1 = pts[0, 0], pts[-1, 0]
            lower = name.endswith("lower")
            for j, vi in enumerate(idx):
                if vi in seen:
                    continue
                seen.add(vi)
                u = (pts[j, 0] - x0) / (x1 - x0)
                for wk, (_, fp) in zip(_spline_weights(u, u_k), knots):
                    if wk:
                        drive(vi, fp, wk)
                # jaw carries the lower lip (corners by half)
                jw = float(self._jaw_weight(u)) if (lower or vi in corners) else 0.0
                Gd[vi, 1, 2] += jw * fapu["MNS"]          # FAP 3 open_jaw: down
                Gd[vi, 0, 14] += jw * -fapu["MW"]         # FAP 15 shift_jaw: face's right
                # lip push (depth) seen from the front: the mouth narrows
                k = PROTRUSION_NARROWING * (V[vi, 0] - mouth_cx) / (0.5 * mw0) * fapu["MNS"]
                if vi in corners:
                    Gd[vi, 0, 15] -= 0.5 * k
                    Gd[vi, 0, 16] -= 0.5 * k
                else:
                    Gd[vi, 0, 15 if lower else 16] -= k
        Gd[chin_i, 1, 2] += fapu["MNS"]
        Gd[chin_i, 0, 14] += -fapu["MW"]
        for side, (up_fap, lo_fap) in (("left", (19, 21)), ("right", (20, 22))):
            L = eye_lids[side]
            for vi, wgt in zip(L["upper"], _LID_WEIGHTS):
                Gd[vi, :, up_fap - 1] += wgt * _dir2d(up_fap) * fapu["IRISD"]
            for vi, wgt in zip(L["lower"], _LID_WEIGHTS):
                Gd[vi, :, lo_fap - 1] += wgt * _dir2d(lo_fap) * fapu["IRISD"]
            for vi, wgt in zip(L["lash"], _LID_WEIGHTS):
                Gd[vi, :, up_fap - 1] += 0.85 * wgt * _dir2d(up_fap) * fapu["IRISD"]
            for vi, wgt in zip(L["crease"], _LID_WEIGHTS):  # the lid skin unfolds evenly
                Gd[vi, :, up_fap - 1] += 0.45 * wgt * _dir2d(up_fap) * fapu["IRISD"]
        brow_fps = {"left": ("4.1", "4.3", "4.5"), "right": ("4.2", "4.4", "4.6")}
        for side, ids in brow_fps.items():
            for vi, wk in brow_pts[side]:
                for fp, wgt in zip(ids, wk):
                    if wgt:
                        drive(vi, fp, wgt)
            # the lid crease follows its brow by half (the lid skin stretches over both)
            b = annotation.brows[side]
            for vi in eye_lids[side]["crease"]:
                u = (V[vi, 0] - b[0, 0]) / (b[2, 0] - b[0, 0])  # 0 inner .. 1 outer
                for fp, wgt in zip(ids, _hat_weights(float(np.clip(u, 0, 1)), (0.0, 0.5, 1.0))):
                    if wgt:
                        drive(vi, fp, 0.5 * wgt)
        # the jaw carries the chin region: free points below the lower lip inside the
        # mouth-and-chin box follow FAP 3 with a smooth weight (1 under the lip and
        # at the chin, fading to 0 at the box sides and bottom), as a rigid jaw would
        lower_y = lambda x: np.interp(x, m["outer_lower"][:, 0], m["outer_lower"][:, 1],  # noqa: E731
                                      left=m["outer_lower"][0, 1], right=m["outer_lower"][-1, 1])
        half_w = 0.5 * (box[2] - box[0])
        cx_box = 0.5 * (box[0] + box[2])
        for vi in range(n_static_end, nv):
            x, y = V[vi]
            if not (box[0] < x < box[2] and box[1] < y < box[3]) or y <= lower_y(x):
                continue
            wx = 0.5 * (1 + math.cos(math.pi * min(1.0, abs(x - cx_box) / half_w)))
            wy = 1.0 if y <= chin[1] else max(0.0, (box[3] - y) / (box[3] - chin[1]))
            wy = 0.5 * (1 - math.cos(math.pi * wy))
            Gd[vi, 1, 2] += wx * wy * fapu["MNS"]
            Gd[vi, 0, 14] += wx * wy * -fapu["MW"]
            is_free[vi] = False
        # cheeks: puff (39/40, ES) pushes the zone outward, lift (41/42, ENS) raises it,
        # with a raised-cosine weight from 1 at the outline point to 0 on the zone's edge
        for side, (puff, lift) in (("left", (39, 41)), ("right", (40, 42))):
            for vi, wgt in st.cheek_pts.get(side, ()):
                Gd[vi, :, puff - 1] += wgt * _dir2d(puff) * fapu["ES"]
                Gd[vi, :, lift - 1] += wgt * _dir2d(lift) * fapu["ENS"]
        self._jaw_u_x = (x_cr, x_cl)
        st.Gd, st.fp_faps = Gd, fp_faps

    def _pose_offset(self, st: SimpleNamespace) -> None:
        """The picture's own mouth opening as FAPs, and the neutral mesh it implies."""
        m, fapu, V, contact, fp_faps, Gd, is_free = st.m, self.fapu, st.V, st.contact, st.fp_faps, st.Gd, st.is_free
        contour_idx, chin_i = st.contour_idx, st.chin_i
        pose = np.zeros(N_FAPS)
        mns = fapu["MNS"]
        for name, sign in (("inner_upper", 1.0), ("inner_lower", -1.0)):
            for u, fp in LIP_KNOTS[name][1:-1]:
                pic = contour_at(m[name], u)
                neu = contour_at(contact, u)
                for n in fp_faps.get(fp, ()):
                    if FAPS[n - 1].direction in ("up", "down"):
                        pose[n - 1] = sign * (pic[1] - neu[1]) / mns
        for i_n, o_n in INNER_TO_OUTER.items():
            pose[o_n - 1] = pose[i_n - 1]
        # whole FAP units, as frames carry them: a wire frame equal to the pose is
        # then exactly the pose (the neutral lips absorb the < 0.5 unit rounding)
        pose = np.rint(pose)
        self.pose = pose
        driven_disp_pose = (Gd @ pose)
        d_idx = np.flatnonzero(~is_free)
        f_idx = np.flatnonzero(is_free)
        neutral = V.copy()
        neutral[d_idx] -= driven_disp_pose[d_idx]
        neutral[contour_idx["inner_upper"]] = contact
        neutral[contour_idx["inner_lower"]] = contact
        residual = np.zeros_like(V)
        inner = np.concatenate([self._contours["inner_upper"], self._contours["inner_lower"]])
        residual[inner] = V[inner] - neutral[inner] - driven_disp_pose[inner]
        self._gap_pose = self._gap(pose)
        self._residual = residual[d_idx]
        self._neutral_d = neutral[d_idx]
        self._Gd = Gd[d_idx].reshape(-1, N_FAPS)
        self._d_idx, self._f_idx = d_idx, f_idx
        self._chin_i = chin_i
        self._neutral_inner = contact
        st.d_idx, st.f_idx = d_idx, f_idx

    def _bake_harmonic(self, st: SimpleNamespace) -> None:
        """Harmonic interpolation from the driven to the free vertices, baked as a matrix."""
        V, nv, d_idx, f_idx = st.V, st.nv, st.d_idx, st.f_idx
        edges = np.concatenate([self.triangles[:, [0, 1]], self.triangles[:, [1, 2]],
                                self.triangles[:, [2, 0]]])
        edges = np.unique(np.sort(edges, axis=1), axis=0)
        length = np.linalg.norm(V[edges[:, 0]] - V[edges[:, 1]], axis=1)
        wts = 1.0 / np.maximum(length, 1e-6)
        Lap = np.zeros((nv, nv))
        np.add.at(Lap, (edges[:, 0], edges[:, 1]), -wts)
        np.add.at(Lap, (edges[:, 1], edges[:, 0]), -wts)
        Lap[np.arange(nv), np.arange(nv)] = -Lap.sum(axis=1)
        if len(f_idx):
            self._M = -np.linalg.solve(Lap[np.ix_(f_idx, f_idx)], Lap[np.ix_(f_idx, d_idx)])
        else:
            self._M = np.zeros((0, len(d_idx)))

    def _rest_raster(self, st: SimpleNamespace) -> None:
        """Which triangle covers each pixel at rest, pixel buffers, the head-rotation weights."""
        m, V, h, w, chin = st.m, st.V, st.h, st.w, st.chin
        head_c, head_r, mns0, es0 = st.head_c, st.head_r, st.mns0, st.es0
        self._L0 = np.full(h * w, -1, dtype=np.int32)
        ids = np.arange(len(self.triangles), dtype=np.int32)
        rasterize(V[self.triangles], ids, self.shape, self._L0)
        if np.any(self._L0 < 0):  # pixel centres on the hull edge missed by round-off
            miss = np.flatnonzero(self._L0 < 0)
            from scipy.spatial import cKDTree
            cent = V[self.triangles].mean(axis=1)
            _, near = cKDTree(cent).query(np.stack([miss % w, miss // w], -1))
            self._L0[miss] = near
        self._pix_order = np.argsort(self._L0, kind="stable")
        self._pix_count = np.bincount(self._L0, minlength=len(self.triangles))
        self._pix_start = np.concatenate([[0], np.cumsum(self._pix_count)[:-1]])
        self._lab = self._L0.copy()
        self._A = np.zeros((len(self.triangles), 3, 2))
        self._pil_image = None  # the picture as a Pillow image, made by the first head turn
        self._VT = self.vertices[self.triangles]   # each triangle's corners in the picture
        self._flat_sat: tuple[np.ndarray, np.ndarray] | None = None  # see _flat_source
        self._A_identity = np.zeros((len(self.triangles), 3, 2))
        self._A_identity[:, 0, 0] = self._A_identity[:, 1, 1] = 1.0
        self._pxf = (np.arange(h * w) % w).astype(np.float32)
        self._pyf = (np.arange(h * w) // w).astype(np.float32)
        self._px = (np.arange(h * w) % w).astype(np.float64)
        self._py = (np.arange(h * w) // w).astype(np.float64)
        self._picture_open = float(np.max(m["inner_lower"][:, 1] - m["inner_upper"][:, 1])) >= 1.0
        # head region weight for the similarity blend: 1 inside the head, 0 outside
        rr = np.sqrt(((V[:, 0] - head_c[0]) / head_r[0]) ** 2 + ((V[:, 1] - head_c[1]) / head_r[1]) ** 2)
        self._head_vw = 0.5 * (1 + np.cos(np.pi * np.clip((rr - 1.0) / 0.35, 0, 1)))
        self._pivot = np.array([float(chin[0]), float(chin[1]) + 0.8 * mns0])
        self._head_radius = _HEAD_RADIUS_ES * es0

    def _eyeballs(self, st: SimpleNamespace) -> None:
        """Per eye: the lid vertices in order, the iris disc, the eyeball radius, and the
        sclera and iris colours the picture shows (medians inside its opening)."""
        self._eyes = {}
        h, w = self.shape
        for side, (yaw, pitch, dilate) in (("left", (23, 25, 29)), ("right", (24, 26, 30))):
            L = st.eye_lids[side]
            upper = [L["corners"][0], *L["upper"], L["corners"][1]]
            lower = [L["corners"][0], *L["lower"], L["corners"][1]]
            e = self.annotation.eyes[side]
            width = float(np.linalg.norm(e["outer"] - e["inner"]))
            r_iris = _IRIS_RADIUS_EW * width
            E = SimpleNamespace(upper=np.array(upper), lower=np.array(lower), yaw=yaw, pitch=pitch,
                                dilate=dilate, pupil=np.asarray(e["pupil"], dtype=np.float64),
                                r_iris=r_iris, r_ball=_EYEBALL_RADIUS_EW * width,
                                inset=max(1.0, 0.04 * float(e["lower"][1] - e["upper"][1])))
            # the iris may turn until its centre is half an iris radius inside the corners
            xs = self.vertices[E.upper, 0]
            E.dx = (float(xs.min()) + 0.5 * r_iris - E.pupil[0], float(xs.max()) - 0.5 * r_iris - E.pupil[0])
            E.dy = (float(e["upper"][1]) - E.pupil[1], float(e["lower"][1]) - E.pupil[1])
            E.rest_lids = self._lid_curves(self.vertices[E.upper], self.vertices[E.lower])
            x0, x1 = int(math.floor(xs.min())), int(math.ceil(xs.max()))
            y0 = max(0, int(math.floor(self.vertices[E.upper, 1].min())))
            y1 = min(h - 1, int(math.ceil(self.vertices[E.lower, 1].max())))
            yy, xx = np.mgrid[y0:y1 + 1, max(0, x0):min(w - 1, x1) + 1]
            p = np.stack([xx.ravel(), yy.ravel()], 1).astype(np.float64)
            inside = self._in_opening(p, E.rest_lids, E.inset)
            rr = np.linalg.norm(p - E.pupil, axis=1)
            px = self.image[p[:, 1].astype(int), p[:, 0].astype(int)]
            sclera = px[inside & (rr > r_iris + 1.5)]
            iris = px[inside & (rr > 0.6 * r_iris) & (rr < 0.9 * r_iris)]
            E.sclera = np.median(sclera, axis=0) if len(sclera) else np.array([240.0, 240.0, 240.0])
            E.iris = np.median(iris, axis=0) if len(iris) else E.sclera * 0.4
            self._eyes[side] = E

    @staticmethod
    def _lid_curves(upper: np.ndarray, lower: np.ndarray) -> tuple[float, float, np.ndarray, np.ndarray]:
        """Corner x range and the two lid edges as parabolas y(x) (the five points of each lid
        lie on one: the drawing's lids are parabolas, and a blink moves them by parabola weights)."""
        return (float(min(upper[0, 0], upper[-1, 0])), float(max(upper[0, 0], upper[-1, 0])),
                np.polyfit(upper[:, 0], upper[:, 1], 2), np.polyfit(lower[:, 0], lower[:, 1], 2))

    @staticmethod
    def _in_opening(p: np.ndarray, lids: tuple, inset: float) -> np.ndarray:
        """Points (n, 2) inside an eye opening, *inset* px inside its lid edges (lash lines kept)."""
        xa, xb, up, lo = lids
        x, y = p[:, 0], p[:, 1]
        return (x > xa) & (x < xb) & (y > np.polyval(up, x) + inset) & (y < np.polyval(lo, x) - inset)

    def _draw_eyeballs(self, out: np.ndarray, pos: np.ndarray, f: np.ndarray) -> None:
        """Gaze (23-26, AU) and pupil size (29/30, IRISD) drawn into the eye openings.

        A picture has no eyeball behind its lids, so the eyeball is made from the picture:
        inside the current opening (the lids where the frame puts them), the iris disc is
        the picture's, moved by the eyeball radius x sin(angle) (the pupil's radius remapped
        for 29/30); where the iris was and is no more, the picture's sclera colour; where the
        moved iris reaches under the picture's own lids, the iris colour. The eye's corners
        give the head's similarity (output -> picture), so a turned head turns its eyes."""
        au, irisd = self.fapu["AU"], self.fapu["IRISD"]
        h, w = self.shape
        for E in self._eyes.values():
            yaw, pitch, dil = f[E.yaw - 1], f[E.pitch - 1], f[E.dilate - 1]
            if yaw == 0 and pitch == 0 and dil == 0:
                continue
            shift = (math.sin(yaw * au) * _dir2d(E.yaw) + math.sin(pitch * au) * _dir2d(E.pitch)) * E.r_ball
            shift = np.array([np.clip(shift[0], *E.dx), np.clip(shift[1], *E.dy)])
            a, b = E.upper[0], E.upper[-1]
            Pa, Pb = complex(*pos[a]), complex(*pos[b])
            Va, Vb = complex(*self.vertices[a]), complex(*self.vertices[b])
            z = (Vb - Va) / (Pb - Pa)  # output -> picture, a similarity (the head's)
            ring = pos[np.concatenate([E.upper, E.lower])]
            x0, y0 = np.maximum(np.floor(ring.min(axis=0)).astype(int), 0)
            x1, y1 = np.minimum(np.ceil(ring.max(axis=0)).astype(int), (w - 1, h - 1))
            if x1 < x0 or y1 < y0:
                continue
            yy, xx = np.mgrid[y0:y1 + 1, x0:x1 + 1]
            pc = Va + (xx.ravel() + 1j * yy.ravel() - Pa) * z
            p = np.stack([pc.real, pc.imag], 1)
            up = np.stack([(Va + (complex(*q) - Pa) * z) for q in pos[E.upper]])
            lo = np.stack([(Va + (complex(*q) - Pa) * z) for q in pos[E.lower]])
            lids = self._lid_curves(np.stack([up.real, up.imag], 1), np.stack([lo.real, lo.imag], 1))
            sel = self._in_opening(p, lids, E.inset)
            if not np.any(sel):
                continue
            p = p[sel]
            dst = (yy.ravel()[sel] * w + xx.ravel()[sel])
            r_disc = E.r_iris + 1.5  # the drawn iris's soft edge travels with it
            rel = p - shift - E.pupil
            rr = np.hypot(rel[:, 0], rel[:, 1])
            new = rr < r_disc
            rp = _PUPIL_RADIUS_IRIS * E.r_iris
            rp_now = float(np.clip(rp + dil * irisd, 0.15 * E.r_iris, 0.85 * E.r_iris))
            src_r = np.where(rr < rp_now, rr * rp / rp_now,
                             rp + (rr - rp_now) * (E.r_iris - rp) / (E.r_iris - rp_now))
            src_r = np.where(rr < E.r_iris, src_r, rr)
            q = E.pupil + rel * (src_r / np.maximum(rr, 1e-9))[:, None]
            col = np.empty((len(p), 3), np.uint8)
            seen = new & self._in_opening(q, E.rest_lids, E.inset)
            col[seen] = sample_bilinear(self.image, q[seen, 0], q[seen, 1])
            col[new & ~seen] = np.rint(E.iris).astype(np.uint8)
            old = ~new & (np.hypot(*(p - E.pupil).T) < r_disc)
            col[old] = np.rint(E.sclera).astype(np.uint8)
            flat = out.reshape(-1, 3)
            keep = new | old
            flat[dst[keep]] = col[keep]

    # ------------------------------------------------------------------ driver
    @staticmethod
    def _jaw_weight(u):
        """Share of the chin's travel at relative lip position u (0 right corner .. 1 left)."""
        j = JAW_LIP_SHARE
        return np.interp(u, (0.0, 0.25, 0.5, 0.75, 1.0),
                         (j["corner"], j["side"], j["middle"], j["side"], j["corner"]))

    def _gap(self, fap: np.ndarray) -> float:
        """Inner-lip gap at the middle (px) implied by *fap*, relative to closed lips."""
        mns = self.fapu["MNS"]
        return (-fap[3] - fap[4] + JAW_LIP_SHARE["middle"] * fap[2]) * mns

    def vertex_positions(self, fap: np.ndarray) -> np.ndarray:
        """(N, 2) pixel positions of every mesh vertex for a 68-FAP vector (head rotation excluded)."""
        fap = np.array(fap, dtype=np.float64)
        # eyelids meet and stop: upper + lower closure cannot exceed one IRISD0
        for up_n, lo_n in ((19, 21), (20, 22)):
            total = fap[up_n - 1] + fap[lo_n - 1]
            if total > 1024:
                fap[up_n - 1] *= 1024 / total
                fap[lo_n - 1] *= 1024 / total
        # a cheek puffs and lifts only so far (past that its triangles would fold)
        lim = self.puff_limits
        fap[38:42] = np.clip(fap[38:42], -lim[38:42], lim[38:42])
        drv = self._neutral_d + (self._Gd @ fap).reshape(-1, 2)
        if self._gap_pose > 0.5:
            ratio = float(np.clip(self._gap(fap) / self._gap_pose, 0.0, 3.0))
            drv = drv + ratio * self._residual
        pos = np.empty_like(self.vertices)
        pos[self._d_idx] = drv
        # pressed lips (lower inner lip above the upper) touch at their mean instead
        iu, il = self._contours["inner_upper"], self._contours["inner_lower"]
        cross = pos[il, 1] < pos[iu, 1]
        if np.any(cross):
            mid = 0.5 * (pos[iu[cross]] + pos[il[cross]])
            pos[iu[cross]] = mid
            pos[il[cross]] = mid
        pos[self._f_idx] = self.vertices[self._f_idx] + self._M @ (pos[self._d_idx] - self.vertices[self._d_idx])
        return pos

    @staticmethod
    def effective_fap(values: np.ndarray, driven: np.ndarray) -> np.ndarray:
        """FAP values with undriven FAPs at rest (0) and a missing inner- or outer-lip twin
        copied from the driven one: ``interpret``'s rules without FAP 1/2 and the tongue
        (a consumer gets all of them from ``fapstream.consumers.interpret``)."""
        v = np.where(driven, np.asarray(values, dtype=np.float64), 0.0)
        for i_n, o_n in INNER_TO_OUTER.items():
            if driven[i_n - 1] and not driven[o_n - 1]:
                v[o_n - 1] = v[i_n - 1]
            elif driven[o_n - 1] and not driven[i_n - 1]:
                v[i_n - 1] = v[o_n - 1]
        return v

    # ------------------------------------------------------------------ render
    def render(self, fap: np.ndarray | Mapping[int, float] | None = None, *,
               static_eps_px: float = _EPS_PX) -> np.ndarray:
        """Render one frame: (H, W, 3) uint8.

        Parameters
        ----------
        fap : 68 FAP values (index = FAP number - 1, FAPU units) or ``{number: value}``;
            None = neutral. Apply ``effective_fap`` first for wire frames.
        static_eps_px : vertices that moved less than this many pixels count as
            static; a negative value sends every triangle through the warp (tests).
        """
        f = np.zeros(N_FAPS)
        if isinstance(fap, Mapping):
            for n, v in fap.items():
                f[int(n) - 1] = float(v)
        elif fap is not None:
            f[:] = np.asarray(fap, dtype=np.float64)
        h, w = self.shape
        pos = self.vertex_positions(f)
        head = f[47:50]
        self._contact_now = self._neutral_inner
        V = self.vertices
        if np.any(head != 0):
            speech_pos = pos
            pos = self._head(pos, head)
            self._contact_now = self._head(self._neutral_inner, head,
                                           self._head_vw[self._contours["inner_upper"]])
            if static_eps_px >= 0:
                by_speech = np.max(np.abs(speech_pos - V), axis=1) > static_eps_px
                out = self._render_turned(pos, by_speech[self.triangles].any(axis=1), f)
                self._draw_on_top(out, pos, f)
                return out
        moved = np.max(np.abs(pos - V), axis=1) > static_eps_px
        tri_moving = moved[self.triangles].any(axis=1) if static_eps_px >= 0 else \
            np.ones(len(self.triangles), dtype=bool)
        out = self.image.copy()
        self.last_cavity = np.zeros(0, dtype=np.int64)
        if np.any(tri_moving):
            self._warp_region(out, pos, tri_moving, f)
        self._draw_on_top(out, pos, f)
        return out

    def _draw_on_top(self, out: np.ndarray, pos: np.ndarray, f: np.ndarray) -> None:
        """What the warp cannot move, drawn over the warped frame: eyeballs, a thrust tongue."""
        if np.any(f[22:26]) or np.any(f[28:30]):
            self._draw_eyeballs(out, pos, f)
        if f[44] > 0:
            self._draw_tongue_out(out, pos, f)

    def _render_turned(self, pos: np.ndarray, tri_speech: np.ndarray, f: np.ndarray) -> np.ndarray:
        """A frame with the head turned: the whole head moves, so instead of resampling it
        pixel by pixel in numpy, the piecewise-affine map (output -> picture) is evaluated
        exactly at the corners of ``TURN_TILE_PX`` tiles and Pillow's MESH transform (C)
        resamples the picture through it, bilinear inside each tile. Away from the mouth
        and the eyes the map is one similarity (head) faded smoothly to the identity (the
        picture's edge), so the tile corners carry it to well under a pixel.

        Where the map bends inside a tile (lips, lids, the jaw's edges) the tiles' bilinear
        map is checked against the exact map at each tile's centre and edge midpoints
        (issue 18, measured in ``docs/performance.md``):

        * off by more than ``_SUB_TOL_PX``: the tile goes to Pillow as four half-size
          tiles, their corners exact too;
        * off by more than ``_EXACT_TOL_PX``, or reached by a mouth-hole triangle: the
          pixels of the triangles speech moved there are warped exactly on top (numpy),
          the mouth hole drawn as cavity; a tile covered whole is not resampled first.

        Pillow's bilinear costs ~25 ns a pixel, the exact numpy warp ~120: so the exact
        warp is kept to where it is needed (inside one big jaw triangle the map is affine
        and a tile is exact). A tile whose source is one flat colour (a cartoon's fills)
        is filled, not resampled. (Merging tiles into bigger boxes was tried and dropped:
        the checks cost more than the ~0.4 us per box they saved.)

        ``render(..., static_eps_px=-1)`` keeps the exact warp of every triangle;
        ``tests/renderers/cartoon2d/test_head_turn.py`` compares the two."""
        from PIL import Image

        h, w = self.shape
        T = self.triangles
        Q = pos[T]
        A = self._A
        _affine_maps(Q, self._VT, A, self._A_identity)  # [x y 1] @ A = source
        g = TURN_TILE_PX
        xn = np.minimum(np.arange(-(-w // g) + 1) * g, w).astype(np.float64)
        yn = np.minimum(np.arange(-(-h // g) + 1) * g, h).astype(np.float64)
        nx, ny = len(xn), len(yn)
        nty, ntx = ny - 1, nx - 1
        # the exact map on a lattice at half the tile size: the tile corners (even, even),
        # centres (odd, odd), horizontal-edge (even, odd) and vertical-edge midpoints (odd, even)
        xh = np.empty(2 * nx - 1)
        xh[0::2], xh[1::2] = xn, (xn[:-1] + xn[1:]) / 2
        yh = np.empty(2 * ny - 1)
        yh[0::2], yh[1::2] = yn, (yn[:-1] + yn[1:]) / 2
        lab = np.full(len(xh) * len(yh), -1, dtype=np.int32)
        rasterize((Q + 0.5) / (g / 2), np.arange(len(T), dtype=np.int32), (len(yh), len(xh)), lab)
        X, Y = np.tile(xh - 0.5, len(yh)), np.repeat(yh - 0.5, len(xh))
        t = np.maximum(lab, 0)
        inside = lab >= 0  # off the mesh (outside the picture) a point stays put
        MX = np.where(inside, X * A[t, 0, 0] + Y * A[t, 1, 0] + A[t, 2, 0], X).reshape(len(yh), len(xh))
        MY = np.where(inside, X * A[t, 0, 1] + Y * A[t, 1, 1] + A[t, 2, 1], Y).reshape(len(yh), len(xh))
        SX, SY = MX[0::2, 0::2], MY[0::2, 0::2]
        # tiles whose four corners stay put are the picture itself: copied, not resampled
        still = lambda S, grid: np.abs(S - grid) <= 1e-6  # noqa: E731
        cs = still(SX, xn[None, :] - 0.5) & still(SY, yn[:, None] - 0.5)
        moving = ~(cs[:-1, :-1] & cs[1:, :-1] & cs[1:, 1:] & cs[:-1, 1:])
        # how far the tiles' bilinear map is off the exact one, per tile
        mid = lambda M, a, b: np.abs(M[a] - (M[b[0]] + M[b[1]]) / 2)  # noqa: E731
        err = np.zeros((nty, ntx))
        for M in (MX, MY):
            S = M[0::2, 0::2]
            err = np.maximum.reduce([err, np.abs(M[1::2, 1::2] - (S[:-1, :-1] + S[1:, :-1] + S[1:, 1:]
                                                                  + S[:-1, 1:]) / 4)])
            eh = mid(M, np.s_[0::2, 1::2], (np.s_[0::2, 0:-1:2], np.s_[0::2, 2::2]))   # (ny, ntx)
            ev = mid(M, np.s_[1::2, 0::2], (np.s_[0:-1:2, 0::2], np.s_[2::2, 0::2]))   # (nty, nx)
            err = np.maximum.reduce([err, eh[:-1], eh[1:], ev[:, :-1], ev[:, 1:]])
        # partial tiles at the right and bottom edges: their midpoints are not on the lattice
        if w % g:
            err[:, -1] = np.inf
        if h % g:
            err[-1, :] = np.inf
        self.last_cavity = np.zeros(0, dtype=np.int64)
        exact = self._turned_exact(Q, np.flatnonzero(tri_speech), err > _EXACT_TOL_PX)
        if exact is not None:
            # a tile whose every pixel is warped exactly below need not be resampled first
            per_tile = np.bincount((exact[1] // g) * ntx + exact[0] // g, minlength=nty * ntx)
            moving &= per_tile.reshape(nty, ntx) < g * g
        sub = moving & (err > _SUB_TOL_PX) & np.isfinite(err)
        iy, ix = np.nonzero(moving & ~sub)
        # source quads (NW, SW, SE, NE) of the whole tiles
        quads = np.stack([SX[iy, ix], SY[iy, ix], SX[iy + 1, ix], SY[iy + 1, ix], SX[iy + 1, ix + 1],
                          SY[iy + 1, ix + 1], SX[iy, ix + 1], SY[iy, ix + 1]], -1)
        # a tile whose source lies in one flat colour (a cartoon's fills) comes out that colour:
        # filled, not resampled (bilinear of equal pixels is that pixel, exactly)
        flat = self._flat_source(quads) & (ix < w // g) & (iy < h // g)
        rs = ~flat
        boxes = np.stack([xn[ix[rs]], yn[iy[rs]], xn[ix[rs] + 1], yn[iy[rs] + 1]], -1)
        quads = quads[rs]
        if np.any(sub):
            # the half-size tiles: corners on the half lattice
            sy_, sx_ = np.nonzero(sub)
            hy = (2 * sy_[:, None] + np.array([0, 0, 1, 1])).ravel()
            hx = (2 * sx_[:, None] + np.array([0, 1, 0, 1])).ravel()
            boxes = np.concatenate([boxes, np.stack([xh[hx], yh[hy], xh[hx + 1], yh[hy + 1]], -1)])
            quads = np.concatenate([quads, np.stack([MX[hy, hx], MY[hy, hx], MX[hy + 1, hx], MY[hy + 1, hx],
                                                     MX[hy + 1, hx + 1], MY[hy + 1, hx + 1], MX[hy, hx + 1],
                                                     MY[hy, hx + 1]], -1)])
        pil = self._pil_image
        if pil is None:
            pil = self._pil_image = Image.fromarray(self.image)
        # Pillow's pixel centres sit at +0.5, ours at integers
        out = np.array(_mesh_transform(pil, boxes.astype(int), quads + 0.5, base=pil))
        if np.any(flat):
            fy, fx = iy[flat], ix[flat]
            colour = self.image[np.floor(SY[fy, fx]).astype(np.int64), np.floor(SX[fy, fx]).astype(np.int64)]
            st = out.strides   # out as (tile row, tile column, y, x, channel): a view
            tiles = np.lib.stride_tricks.as_strided(out, shape=(h // g, w // g, g, g, 3),
                                                    strides=(g * st[0], g * st[1], st[0], st[1], st[2]))
            tiles[fy, fx] = colour[:, None, None, :]
        if exact is not None:
            xi, yi, t = exact
            self._sample_into(out, yi * w + xi, t, xi.astype(np.float32), yi.astype(np.float32), pos, f)
        return out

    def _flat_source(self, quads: np.ndarray) -> np.ndarray:
        """Per source quad (x, y of its four corners, ours: pixel centres at integers): True
        when every picture pixel a bilinear sample inside it can read has one colour.

        The quad's samples lie in its corners' hull, so the box from ``floor(min)`` to
        ``floor(max) + 1`` holds every pixel they read; it is one colour when no two
        neighbouring pixels in it differ, which two summed-area tables of "differs from
        the right / lower neighbour" (made once per picture) answer in O(1) per quad.
        Boxes reaching past the picture's edge count as not flat."""
        sat = self._flat_sat
        if sat is None:
            img = self.image
            sat = self._flat_sat = (_summed_area(np.any(img[:, 1:] != img[:, :-1], axis=2)),   # (h, w-1)
                                    _summed_area(np.any(img[1:] != img[:-1], axis=2)))         # (h-1, w)
        sh, sv = sat
        h, w = self.shape
        q = quads.T   # (8, n): column-wise minima and maxima of four rows beat axis-1 reductions
        x0 = np.floor(np.minimum(np.minimum(q[0], q[2]), np.minimum(q[4], q[6])))
        y0 = np.floor(np.minimum(np.minimum(q[1], q[3]), np.minimum(q[5], q[7])))
        x1 = np.floor(np.maximum(np.maximum(q[0], q[2]), np.maximum(q[4], q[6]))) + 1
        y1 = np.floor(np.maximum(np.maximum(q[1], q[3]), np.maximum(q[5], q[7]))) + 1
        inside = (x0 >= 0) & (y0 >= 0) & (x1 <= w - 1) & (y1 <= h - 1)
        x0, x1 = (np.clip(v, 0, w - 1).astype(np.int64) for v in (x0, x1))
        y0, y1 = (np.clip(v, 0, h - 1).astype(np.int64) for v in (y0, y1))
        # differing right-neighbour pairs in rows y0..y1, columns x0..x1-1, and differing
        # lower-neighbour pairs in rows y0..y1-1, columns x0..x1
        return inside & (_box_count(sh, y0, y1, x0, x1 - 1) == 0) & (_box_count(sv, y0, y1 - 1, x0, x1) == 0)

    def _turned_exact(self, Q: np.ndarray, mt: np.ndarray,
                      need: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
        """The pixels (x, y, triangle) of a turned head to warp exactly: those of the
        triangles *mt* (moved by speech; *Q* every triangle's posed corners) in the tiles
        *need* marks, and in every tile a mouth-hole triangle reaches."""
        if not len(mt):
            return None
        h, w = self.shape
        g = TURN_TILE_PX
        nty, ntx = need.shape
        need = need.copy()
        # a mouth-hole triangle can be smaller than a tile: every tile its box reaches
        Qh = Q[self.hole]
        lo = np.maximum(0, np.floor(Qh.min(axis=1)) // g).astype(np.int64)   # (n, 2): x, y
        hi = (np.floor(Qh.max(axis=1)) // g).astype(np.int64)
        for j0, i0, j1, i1 in np.concatenate([lo, hi], axis=1).tolist():
            if i1 >= i0 and j1 >= j0:   # (a triangle wholly off the picture reaches no tile)
                need[i0:min(nty - 1, i1) + 1, j0:min(ntx - 1, j1) + 1] = True
        # the triangles speech moved, where they are now, that reach those tiles
        tq = np.floor(Q[mt] / g).astype(np.int64)   # (m, 3, 2) tile of each corner
        tj0, ti0 = np.clip(tq.min(axis=1), 0, None).T
        tj1 = np.clip(tq[..., 0].max(axis=1), None, ntx - 1)
        ti1 = np.clip(tq[..., 1].max(axis=1), None, nty - 1)
        ok = (tj1 >= tj0) & (ti1 >= ti0)
        tj1, ti1 = np.maximum(tj1, tj0), np.maximum(ti1, ti0)
        reach = ok & (_box_count(_summed_area(need), ti0, ti1, tj0, tj1) > 0)
        mt = mt[reach]
        if not len(mt):
            return None
        Qm = Q[mt]
        x0, y0 = (int(max(0, np.floor(Qm[..., k].min()))) for k in (0, 1))
        x1 = int(min(w - 1, np.ceil(Qm[..., 0].max())))
        y1 = int(min(h - 1, np.ceil(Qm[..., 1].max())))
        bw, bh = x1 - x0 + 1, y1 - y0 + 1
        if bw <= 0 or bh <= 0:
            return None
        sub = np.full(bw * bh, -1, dtype=np.int32)
        # hole triangles first (self.triangles is ordered hole-first), lips win
        rasterize(Qm - np.array([x0, y0]), mt.astype(np.int32), (bh, bw), sub)
        hit = np.flatnonzero(sub >= 0)
        xi, yi = hit % bw + x0, hit // bw + y0
        keep = need[yi // g, xi // g]
        return xi[keep], yi[keep], sub[hit[keep]]

    def _warp_region(self, out: np.ndarray, pos: np.ndarray, tri_moving: np.ndarray,
                     f: np.ndarray) -> None:
        mt = np.flatnonzero(tri_moving)
        # the pixels the moving triangles cover in the picture: their union does not
        # change (its boundary edges join static vertices), so this is the whole region
        starts, counts = self._pix_start[mt], self._pix_count[mt]
        total = int(counts.sum())
        region = self._pix_order[np.repeat(starts - (np.cumsum(counts) - counts), counts)
                                 + np.arange(total)]
        lab = self._lab
        lab[region] = self._L0[region]
        Q = pos[self.triangles[mt]]
        # hole triangles first (self.triangles is ordered hole-first), lips win
        rasterize(Q, mt.astype(np.int32), self.shape, lab)
        t = lab[region]
        # affine maps output -> picture for the moving triangles (degenerate ones: identity)
        maps = np.empty((len(mt), 3, 2))
        _affine_maps(Q, self._VT[mt], maps, self._A_identity[mt])  # [x y 1] @ A = source
        A = self._A
        A[:] = self._A_identity
        A[mt] = maps
        self._sample_into(out, region, t, self._pxf[region], self._pyf[region], pos, f)

    def _sample_into(self, out: np.ndarray, region: np.ndarray, t: np.ndarray, px: np.ndarray,
                     py: np.ndarray, pos: np.ndarray, f: np.ndarray) -> None:
        """Write output pixels *region* (flat indices at *px*, *py*) of triangles *t*: the
        picture through each triangle's affine map ``self._A``, the mouth hole as cavity."""
        A = self._A
        is_hole = self.hole[t]
        flat = out.reshape(-1, 3)
        if np.any(is_hole):
            sel = ~is_hole
            ts, pxs, pys, dst = t[sel], px[sel], py[sel], region[sel]
        else:
            ts, pxs, pys, dst = t, px, py, region
        # six per-triangle coefficients, gathered per pixel (float32 is exact to
        # ~1e-4 px at 16k px, far below what bilinear sampling resolves)
        c = A.reshape(-1, 6).astype(np.float32).T[:, ts]
        sx = pxs * c[0] + pys * c[2] + c[4]
        sy = pxs * c[1] + pys * c[3] + c[5]
        flat[dst] = sample_bilinear(self.image, sx, sy)
        if np.any(is_hole):
            hp = region[is_hole]
            self.last_cavity = hp
            flat[hp] = self._cavity(px[is_hole].astype(np.float64), py[is_hole].astype(np.float64), pos, f)

    def _cavity(self, x: np.ndarray, y: np.ndarray, pos: np.ndarray, f: np.ndarray) -> np.ndarray:
        """Colours of mouth-hole pixels: the picture's own interior where it has one,
        else the drawn cavity (dark interior, teeth strips, tongue)."""
        cv = self.cavity
        mns0 = self.fapu["MNS"] * 1024
        iu, il = self._contours["inner_upper"], self._contours["inner_lower"]
        xu, yu_c = pos[iu, 0], pos[iu, 1]
        xl, yl_c = pos[il, 0], pos[il, 1]
        yu = np.interp(x, xu, yu_c)
        yl = np.interp(x, xl, yl_c)
        xcr, xcl = xu[0], xu[-1]
        u = np.clip((x - xcr) / max(xcl - xcr, 1e-6), 0.0, 1.0)
        d = y - yu
        e = yl - y
        # static contact line (skull) in output coordinates (head rotation applied),
        # by relative position u
        nc0 = self._neutral_inner
        nc = self._contact_now
        xn = nc[0, 0] + u * (nc[-1, 0] - nc[0, 0])
        yn = np.interp(xn, nc[:, 0], nc[:, 1])
        jaw_dy = f[2] * self.fapu["MNS"] * self._jaw_weight(u)
        depth = np.clip(np.minimum(d, e) / (0.25 * mns0), 0.0, 1.0)[:, None]
        col = np.array(cv.dark, np.float32) * (1 - depth) + np.array(cv.throat, np.float32) * depth
        edge = np.clip(np.minimum(u - cv.teeth_span[0], cv.teeth_span[1] - u) / 0.06, 0.0, 1.0)
        shade = (0.78 + 0.22 * (1 - (2 * u - 1) ** 2))[:, None]
        # eight teeth per strip, a faint line between neighbours
        frac = ((u - cv.teeth_span[0]) / (cv.teeth_span[1] - cv.teeth_span[0]) * 8.0) % 1.0
        gaps = np.where(np.minimum(frac, 1.0 - frac) < 0.05, 0.8, 1.0)[:, None]
        teeth = np.array(cv.teeth, np.float32) * shade * gaps
        # tongue: a dome riding on the jaw, raised by FAPs 44 (tip) and 46 (body)
        raise_px = (0.6 * f[43] + 0.4 * f[45]) * self.fapu["MNS"]
        tongue_y = yn + 0.85 * jaw_dy + cv.tongue_top * mns0 + 0.3 * mns0 * (2 * u - 1) ** 2 - raise_px
        is_tongue = (y >= tongue_y)
        tshade = np.clip(0.75 + 0.25 * (y - tongue_y) / (0.2 * mns0), 0.75, 1.0)[:, None]
        col = np.where(is_tongue[:, None], np.array(cv.tongue, np.float32) * tshade, col)
        # a thrust tongue (FAP 45): its tip in front of the teeth, filling the opening
        # from the lower lip up, in front of everything else the cavity shows
        tip, tip_col = None, None
        tg = self._tongue(pos, f)
        if tg is not None:
            fwd, cx_t, half = tg
            prof = np.sqrt(np.clip(1.0 - ((x - cx_t) / half) ** 2, 0.0, 1.0))
            top = yl - fwd * prof * 0.6 * np.maximum(yl - yu, 0.0)
            tip = (prof > 0) & (y >= top)
            rim = np.where(y - top < 1.2, 0.72, 0.85 + 0.15 * prof)[:, None]
            tip_col = (np.array(cv.tongue, np.float32) * rim + 0.5).astype(np.uint8)
        if not self._picture_open:
            upper_t = (y <= yn + cv.upper_teeth_edge * mns0) & (edge > 0)
            lower_t = (y >= yn + jaw_dy + cv.lower_teeth_edge * mns0) & (edge > 0) & \
                      (y <= yn + jaw_dy + (cv.lower_teeth_edge + 0.12) * mns0)
            tmask = (upper_t | lower_t)[:, None]
            blend = edge[:, None]
            col = np.where(tmask, teeth * blend + col * (1 - blend), col)
            out = (col + 0.5).astype(np.uint8)
            if tip is not None:
                out[tip] = tip_col[tip]
            return out
        out = (col + 0.5).astype(np.uint8)
        # the picture's own interior (its teeth) is fixed to the skull: it stays where
        # the picture has it, relative to the contact line; the lips cover or reveal
        # it. Above it (an upper lip raised further) its top row continues; below it
        # (a jaw opened further) the drawn interior and tongue show.
        m = self.annotation.mouth
        pu, pl = m["inner_upper"], m["inner_lower"]
        x0 = pu[0, 0] + u * (pu[-1, 0] - pu[0, 0])
        yu0 = np.interp(x0, pu[:, 0], pu[:, 1])
        yl0 = np.interp(x0, pl[:, 0], pl[:, 1])
        xn0 = nc0[0, 0] + u * (nc0[-1, 0] - nc0[0, 0])
        y_pic = np.interp(xn0, nc0[:, 0], nc0[:, 1]) + (y - yn)
        inside = y_pic <= yl0
        y_pic = np.where(y_pic < yu0, np.minimum(yu0 + 1.0, yl0), y_pic)
        if np.any(inside):
            out[inside] = sample_bilinear(self.image, x0[inside], y_pic[inside])
        # a soft 1.5 px edge from the picture's interior into the drawn one
        fade = ~inside & (y_pic < yl0 + 1.5)
        if np.any(fade):
            k = ((y_pic[fade] - yl0[fade]) / 1.5)[:, None]
            edge_col = sample_bilinear(self.image, x0[fade], yl0[fade]).astype(np.float32)
            out[fade] = (edge_col * (1 - k) + out[fade].astype(np.float32) * k + 0.5).astype(np.uint8)
        if tip is not None:
            out[tip] = tip_col[tip]
        return out

    def _tongue(self, pos: np.ndarray, f: np.ndarray) -> tuple[float, float, float] | None:
        """A thrust tongue's tip: how far out (0..1 of ``_TONGUE_OUT_MW``), its centre x
        (shifted sideways by FAP 43, MW) and half width (px); None when not thrust."""
        if f[44] <= 0:
            return None
        mw0 = self.fapu["MW"] * 1024
        fwd = float(min(1.0, f[44] * self.fapu["MW"] / (_TONGUE_OUT_MW * mw0)))
        iu = self._contours["inner_upper"]
        xr, xl = pos[iu[0], 0], pos[iu[-1], 0]
        half = min(_TONGUE_HALF_MW * mw0, 0.4 * (xl - xr))
        cx = 0.5 * (xr + xl) + float(f[42] * self.fapu["MW"] * _dir2d(43)[0])
        cx = float(np.clip(cx, xr + half, xl - half)) if xl - xr > 2 * half else 0.5 * (xr + xl)
        return fwd, cx, half

    def _draw_tongue_out(self, out: np.ndarray, pos: np.ndarray, f: np.ndarray) -> None:
        """A tongue thrust past the lips (FAP 45 over ``_TONGUE_LIPS_SHARE``) hangs over the
        lower lip: a rounded tip below the inner lower lip, as long as the mouth is open
        enough to let it out (a closed mouth shows none), with a darker rim and a groove."""
        tg = self._tongue(pos, f)
        if tg is None or tg[0] <= _TONGUE_LIPS_SHARE:
            return
        fwd, cx, half = tg
        iu, il = self._contours["inner_upper"], self._contours["inner_lower"]
        gap = float(np.interp(cx, pos[il, 0], pos[il, 1]) - np.interp(cx, pos[iu, 0], pos[iu, 1]))
        opening = float(np.clip(gap / (0.15 * self.fapu["MNS"] * 1024), 0.0, 1.0))
        hang = (fwd - _TONGUE_LIPS_SHARE) / (1 - _TONGUE_LIPS_SHARE) * _TONGUE_HANG_MW \
            * self.fapu["MW"] * 1024 * opening
        if hang < 0.5:
            return
        h, w = self.shape
        x0, x1 = max(0, int(math.floor(cx - half))), min(w - 1, int(math.ceil(cx + half)))
        lip = np.interp(np.arange(x0, x1 + 1), pos[il, 0], pos[il, 1])
        y0 = max(0, int(math.floor(lip.min() - 1)))
        y1 = min(h - 1, int(math.ceil(lip.max() + hang)))
        if x1 < x0 or y1 < y0:
            return
        yy, xx = np.mgrid[y0:y1 + 1, x0:x1 + 1]
        dxn = (xx - cx) / half
        prof = np.sqrt(np.clip(1.0 - dxn ** 2, 0.0, 1.0))
        y_lip = lip[None, :]
        bottom = y_lip + hang * prof
        mask = (np.abs(dxn) < 1) & (yy >= y_lip - 0.5) & (yy <= bottom)
        shade = 0.8 + 0.2 * prof
        shade = np.where((bottom - yy < 1.5) | (np.abs(dxn) > 1 - 1.5 / half), 0.7, shade)
        groove = (np.abs(xx - cx) < 0.75) & (yy > y_lip + 0.2 * hang) & (yy < bottom - 0.3 * hang)
        shade = np.where(groove, 0.82, shade)
        col = (np.array(self.cavity.tongue, np.float32) * shade[..., None] + 0.5).astype(np.uint8)
        out[y0:y1 + 1, x0:x1 + 1][mask] = col[mask]

    def _head(self, pos: np.ndarray, head: np.ndarray, weights: np.ndarray | None = None) -> np.ndarray:
        """Head pitch/yaw/roll (AU) as a 2D similarity about the neck, applied to the
        mesh vertices (*pos*, all of them unless *weights* are given) with the head
        weight (1 on the head, 0 at the picture's edge)."""
        pitch, yaw, roll = (float(v) * self.fapu["AU"] for v in head)
        # roll to the face's right tilts the top toward the viewer's left:
        # counter-clockwise on screen, i.e. a negative angle with y down.
        c, s = math.cos(-roll), math.sin(-roll)
        shift = np.array([self._head_radius * math.sin(yaw),     # turns to its left: to the viewer's right
                          self._head_radius * math.sin(pitch)])  # pitch down: the face moves down
        d = pos - self._pivot
        rot = np.stack([c * d[:, 0] - s * d[:, 1], s * d[:, 0] + c * d[:, 1]], axis=1) + self._pivot + shift
        wgt = self._head_vw if weights is None else weights
        return pos + wgt[:, None] * (rot - pos)


def _affine_maps(Q: np.ndarray, S: np.ndarray, out: np.ndarray, identity: np.ndarray) -> None:
    """Per triangle the affine map taking its corners *Q* (T, 3, 2) to *S*: ``out[t]`` (3, 2)
    with ``[x y 1] @ out[t]`` = the image of (x, y); degenerate triangles get *identity*.
    Cramer's rule written out (the cofactors of the rows ``[x y 1]``): a tenth of what
    ``np.linalg.det`` and ``solve`` cost on the ~800 small systems of a frame."""
    x0, y0, x1, y1, x2, y2 = Q[:, 0, 0], Q[:, 0, 1], Q[:, 1, 0], Q[:, 1, 1], Q[:, 2, 0], Q[:, 2, 1]
    c00, c10, c20 = y1 - y2, y2 - y0, y0 - y1                               # the x column
    c01, c11, c21 = x2 - x1, x0 - x2, x1 - x0                               # the y column
    c02, c12, c22 = x1 * y2 - x2 * y1, x2 * y0 - x0 * y2, x0 * y1 - x1 * y0  # the 1 column
    det = x0 * c00 + y0 * c01 + c02
    ok = np.abs(det) > 1e-12
    inv = np.divide(1.0, det, out=np.zeros_like(det), where=ok)[:, None]
    s0, s1, s2 = S[:, 0], S[:, 1], S[:, 2]
    out[:, 0] = (c00[:, None] * s0 + c10[:, None] * s1 + c20[:, None] * s2) * inv
    out[:, 1] = (c01[:, None] * s0 + c11[:, None] * s1 + c21[:, None] * s2) * inv
    out[:, 2] = (c02[:, None] * s0 + c12[:, None] * s1 + c22[:, None] * s2) * inv
    if not ok.all():
        out[~ok] = identity[~ok]


def _summed_area(a: np.ndarray) -> np.ndarray:
    """The summed-area table of a 2D array, a zero row and column in front:
    ``sat[r, c]`` = sum of ``a[:r, :c]``."""
    sat = np.zeros((a.shape[0] + 1, a.shape[1] + 1), dtype=np.int64)
    sat[1:, 1:] = a.cumsum(0).cumsum(1)
    return sat


def _box_count(sat: np.ndarray, r0: np.ndarray, r1: np.ndarray, c0: np.ndarray, c1: np.ndarray) -> np.ndarray:
    """Sums of the array behind *sat* over rows r0..r1 and columns c0..c1 (inclusive; an
    empty range sums to 0), one per box, through flat indices (cheaper than 2D gathers)."""
    n = sat.shape[1]
    flat = sat.ravel()
    a, b = r0 * n, (r1 + 1) * n
    return flat[b + c1 + 1] - flat[a + c1 + 1] - flat[b + c0] + flat[a + c0]


def _mesh_transform(pil, boxes: np.ndarray, quads: np.ndarray, *, base=None, public: bool = False):
    """Pillow's ``transform(MESH)``: each box (x0, y0, x1, y1) of a new image from the source
    quadrilateral (NW, SW, SE, NE corners), bilinear; outside the boxes, a copy of *base*
    (an image of *pil*'s size) or black.

    ``Image.transform`` converts every quad to its coefficients in a Python method call
    per box (~40 us each: most of a head-turn frame at 4096 tiles). Here the
    coefficients are computed at once in numpy, exactly as Pillow does, and handed to
    the image core's ``transform``; should that internal call change, the public one
    is used (``public=True`` forces it; a test holds the two to identical pixels).
    """
    from PIL import Image

    size = pil.size
    if not public:
        try:
            out = base.copy() if base is not None else Image.new(pil.mode, size)
            core, src = out.im, pil.im
            bw = (boxes[:, 2] - boxes[:, 0]).astype(np.float64)
            bh = (boxes[:, 3] - boxes[:, 1]).astype(np.float64)
            nw, sw, se, ne = quads[:, 0:2], quads[:, 2:4], quads[:, 4:6], quads[:, 6:8]
            As, At = 1.0 / bw, 1.0 / bh
            coef = np.stack([nw[:, 0], (ne[:, 0] - nw[:, 0]) * As, (sw[:, 0] - nw[:, 0]) * At,
                             (se[:, 0] - sw[:, 0] - ne[:, 0] + nw[:, 0]) * As * At,
                             nw[:, 1], (ne[:, 1] - nw[:, 1]) * As, (sw[:, 1] - nw[:, 1]) * At,
                             (se[:, 1] - sw[:, 1] - ne[:, 1] + nw[:, 1]) * As * At], 1)
            quad, bilinear = Image.Transform.QUAD, Image.Resampling.BILINEAR
            transform = core.transform
            # struct makes the per-box tuples straight from the arrays' bytes (tolist + tuple
            # cost as much as the calls themselves)
            for box, c in zip(struct.iter_unpack("4q", np.ascontiguousarray(boxes, dtype=np.int64).tobytes()),
                              struct.iter_unpack("8d", np.ascontiguousarray(coef, dtype=np.float64).tobytes())):
                transform(box, src, quad, c, bilinear, 1)
            return out
        except (AttributeError, TypeError):  # an internal API that moved: take the public one
            pass
    data = list(zip(map(tuple, boxes.tolist()), map(tuple, quads.tolist())))
    out = pil.transform(size, Image.MESH, data, Image.BILINEAR)
    if base is None:
        return out
    mask = Image.new("L", size, 0)
    for box in data:
        mask.paste(255, box[0])
    return Image.composite(out, base, mask)


@dataclass(frozen=True)
class _CheekZone:
    """An ellipse about a cheek's outline point *c* (pixels), radius *r_out* toward the
    picture's edge (side *out_sign*: +1 image right), *r_in* toward the mouth, *ry* up and
    down. ``rho`` is 0 at *c*, 1 on the edge."""

    c: np.ndarray
    out_sign: float
    r_in: float
    r_out: float
    ry: float

    def rho(self, p: np.ndarray) -> np.ndarray:
        dx = (p[:, 0] - self.c[0]) * self.out_sign
        rx = np.where(dx > 0, self.r_out, self.r_in)
        return np.hypot(dx / rx, (p[:, 1] - self.c[1]) / self.ry)

    def point(self, rho: float, angle: float) -> np.ndarray:
        ca = math.cos(angle)
        rx = self.r_out if ca > 0 else self.r_in
        return self.c + rho * np.array([self.out_sign * rx * ca, self.ry * math.sin(angle)])

    def box(self) -> tuple[float, float, float, float]:
        xs = sorted((self.c[0] + self.out_sign * self.r_out, self.c[0] - self.out_sign * self.r_in))
        return (xs[0], self.c[1] - self.ry, xs[1], self.c[1] + self.ry)


def _signed_area(t: np.ndarray) -> np.ndarray:
    return ((t[:, 1, 0] - t[:, 0, 0]) * (t[:, 2, 1] - t[:, 0, 1])
            - (t[:, 1, 1] - t[:, 0, 1]) * (t[:, 2, 0] - t[:, 0, 0]))
