"""Mapping tables between MPEG-4 FAPs and other face vocabularies.

The tables are data files in ``schemas/mappings/`` (``README.md`` there says
where each correspondence comes from); this module loads and validates them
and derives the conversions:

* **ARKit 52 blendshapes** (``arkit.toml``): ``arkit_to_fap(weights)`` is the
  weighted sum of each shape's FAP vector; ``fap_to_arkit(frame)`` is its
  bounded least-squares inverse (weights in 0..1). ARKit -> FAP -> ARKit is
  exact for any weights in which each pair of opposite shapes (eyeLookIn/Out,
  jawLeft/Right, ...) has one side at zero and mouthLeft/Right are zero (MPEG-4
  cannot tell a sideways mouth from a mix of corner shapes); FAP -> ARKit -> FAP is exact for
  FAP vectors the 52 shapes can express and a least-squares projection for
  the rest (FAPs no ARKit shape moves — head rotation, pupils, ears, most of
  the tongue — come back undriven).
* **Visemes** (``visemes.toml``, ``azure_visemes.toml``): MPEG-4 FAP 1
  (0..14) <-> Oculus/Meta Lipsync names <-> Azure viseme ids (0..21) <-> VRM
  preset weights (aa, ih, ou, ee, oh).

>>> w = fap_to_arkit({3: 512})            # open_jaw = 512 MNS
>>> round(w["jawOpen"], 3)
0.5
>>> mpeg4_to_oculus(10), oculus_to_mpeg4("ih"), mpeg4_to_vrm(11)
('aa', 12, {'ee': 1.0})

Only numpy is needed (no scipy): frames whose pseudo-inverse solution lies in
the box cost one matrix product; the others are solved in batches by the
active-set patterns seen before (one linear solve per pattern) and, for a new
pattern, by a small bounded-variable least-squares loop (BVLS).

Next: ``fapstream.adapters.usd`` uses these tables to drive a face somebody
else built.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Any, Iterable, Mapping

import numpy as np

from .errors import ConfigError, FileFormatError
from .fap import N_FAPS, VISEMES, fap

__all__ = [
    "ARKIT_SHAPES", "VRM_PRESETS", "ArkitMap", "arkit_map", "load_table", "table_path",
    "fap_to_arkit", "arkit_to_fap",
    "mpeg4_to_oculus", "oculus_to_mpeg4", "mpeg4_to_azure", "azure_to_mpeg4",
    "mpeg4_to_vrm", "vrm_to_mpeg4", "viseme_to_vrm", "azure_visemes",
    "azure_to_fap1", "azure_to_oculus", "azure_to_vrm",
]

# Apple's documented order of ARFaceAnchor.BlendShapeLocation (the order ARKit
# face-capture exports, e.g. Live Link Face CSVs, use). arkit.toml must list
# exactly these; the order here is the order of weight vectors.
ARKIT_SHAPES: tuple[str, ...] = (
    "eyeBlinkLeft", "eyeLookDownLeft", "eyeLookInLeft", "eyeLookOutLeft", "eyeLookUpLeft",
    "eyeSquintLeft", "eyeWideLeft", "eyeBlinkRight", "eyeLookDownRight", "eyeLookInRight",
    "eyeLookOutRight", "eyeLookUpRight", "eyeSquintRight", "eyeWideRight",
    "jawForward", "jawLeft", "jawRight", "jawOpen",
    "mouthClose", "mouthFunnel", "mouthPucker", "mouthLeft", "mouthRight",
    "mouthSmileLeft", "mouthSmileRight", "mouthFrownLeft", "mouthFrownRight",
    "mouthDimpleLeft", "mouthDimpleRight", "mouthStretchLeft", "mouthStretchRight",
    "mouthRollLower", "mouthRollUpper", "mouthShrugLower", "mouthShrugUpper",
    "mouthPressLeft", "mouthPressRight", "mouthLowerDownLeft", "mouthLowerDownRight",
    "mouthUpperUpLeft", "mouthUpperUpRight",
    "browDownLeft", "browDownRight", "browInnerUp", "browOuterUpLeft", "browOuterUpRight",
    "cheekPuff", "cheekSquintLeft", "cheekSquintRight", "noseSneerLeft", "noseSneerRight",
    "tongueOut",
)


def table_path(name: str) -> Path:
    """Path of a shipped mapping table, e.g. ``table_path("arkit.toml")``."""
    from fapstream.schemas import path

    return path("mappings", name)


def _toml():
    try:
        import tomllib
    except ModuleNotFoundError:  # Python 3.10
        try:
            import tomli as tomllib  # type: ignore[no-redef]
        except ModuleNotFoundError as e:
            raise ConfigError("reading TOML on Python 3.10 needs 'pip install tomli'") from e
    return tomllib


def load_table(path: str | Path, *, name: str | None = None) -> dict[str, Any]:
    """Read a ``fapstream-mapping`` TOML file (``format``, ``name``, ``version`` checked).

    A bare file name (``"arkit.toml"``) means the shipped table of that name.
    """
    p = Path(path)
    if not p.is_absolute() and not p.exists() and p.parent == Path("."):
        p = table_path(p.name)
    try:
        with open(p, "rb") as f:
            data = _toml().load(f)
    except OSError as e:
        raise FileFormatError(f"cannot read mapping table: {e.strerror}", path=str(p)) from e
    except ValueError as e:  # tomllib.TOMLDecodeError is a ValueError
        raise FileFormatError(f"not valid TOML: {e}", path=str(p)) from e
    if data.get("format") != "fapstream-mapping":
        raise FileFormatError(f"format: expected 'fapstream-mapping', got {data.get('format')!r}",
                              path=str(p))
    if data.get("version") != 1:
        raise FileFormatError(f"version: expected 1, got {data.get('version')!r}", path=str(p))
    if name is not None and data.get("name") != name:
        raise FileFormatError(f"name: expected {name!r}, got {data.get('name')!r}", path=str(p))
    data["_path"] = str(p)
    return data


# ------------------------------------------------------------------ ARKit


def _finite(x: int | float) -> bool:
    try:
        return math.isfinite(x)
    except OverflowError:  # an integer too large for a float
        return False


def _fap_vector(faps: Mapping[str, Any], *, where: str, path: str) -> np.ndarray:
    vec = np.zeros(N_FAPS)
    for key, value in faps.items():
        try:
            f = fap(int(key)) if str(key).isascii() and str(key).isdigit() else fap(str(key))
        except KeyError as e:
            raise FileFormatError(f"{where}: {e.args[0]}", path=path) from None
        if f.number <= 2:
            raise FileFormatError(f"{where}: FAP {f.number} ({f.name}) is high-level; "
                                  "only FAPs 3..68 map to shapes", path=path)
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not _finite(value):
            raise FileFormatError(f"{where}: {f.name} = {value!r} is not a finite number", path=path)
        vec[f.index] = float(value)
    return vec


@dataclass(frozen=True)
class _Axis:
    """One unknown of the inverse: a shape, or a pair of opposite shapes."""

    pos: int          # shape index used for positive values
    neg: int | None   # shape index for negative values (opposite vector), or None
    neg_scale: float  # |neg vector| / |pos vector|


class ArkitMap:
    """The FAP <-> ARKit table as a matrix, with both conversions.

    Parameters
    ----------
    table : the parsed ``arkit.toml`` (``load_table``); default: the shipped one.

    Attributes
    ----------
    shapes : the 52 names, ``ARKIT_SHAPES`` order.
    matrix : float64 (68, 52): column *k* = FAP values (FAP units) of shape *k* at weight 1.
    covered : bool (68,): FAPs some shape moves (the others cannot be expressed).
    no_inverse : shapes marked ``inverse = false`` (their FAP vector is a mix of
        other shapes'; FAP -> ARKit returns 0 for them).
    """

    def __init__(self, table: Mapping[str, Any] | None = None) -> None:
        table = load_table("arkit.toml", name="arkit") if table is None else table
        path = str(table.get("_path", "arkit.toml"))
        rows = table.get("shape")
        if not isinstance(rows, list):
            raise FileFormatError("expected [[shape]] tables", path=path)
        cols: dict[str, np.ndarray] = {}
        no_inverse: set[str] = set()
        for i, row in enumerate(rows):
            if not isinstance(row, Mapping):
                raise FileFormatError(f"shape[{i}]: expected a table, got {row!r}", path=path)
            name = row.get("name")
            where = f"shape[{i}] ({name})"
            if name not in ARKIT_SHAPES:
                raise FileFormatError(f"{where}: not an ARKit blendshape name", path=path)
            if name in cols:
                raise FileFormatError(f"{where}: listed twice", path=path)
            if not isinstance(row.get("faps"), Mapping) or not row["faps"]:
                raise FileFormatError(f"{where}: needs a non-empty 'faps' table", path=path)
            cols[name] = _fap_vector(row["faps"], where=where, path=path)
            if row.get("inverse", True) is False:
                no_inverse.add(name)
        missing = [s for s in ARKIT_SHAPES if s not in cols]
        if missing:
            raise FileFormatError(f"missing ARKit shapes: {', '.join(missing)}", path=path)
        self.shapes = ARKIT_SHAPES
        self.matrix = np.stack([cols[s] for s in ARKIT_SHAPES], axis=1)
        self.covered = np.any(self.matrix != 0, axis=1)
        self._index = {s: i for i, s in enumerate(ARKIT_SHAPES)}
        self._mirror = np.array([self._index[_mirror_name(s)] for s in ARKIT_SHAPES])
        self.no_inverse = frozenset(no_inverse)
        self._axes = self._pair_opposites()
        # Rows are scaled per FAP so a residual of one AU (1e-5 rad) does not
        # weigh like one MNS: each FAP's scale is its largest gain in the table.
        scale = np.abs(self.matrix).max(axis=1)
        self._row_w = np.where(scale > 0, 1.0 / np.where(scale > 0, scale, 1.0), 0.0)
        self._A = self._row_w[:, None] * self.matrix[:, [a.pos for a in self._axes]]
        self._pinv = np.linalg.pinv(self._A)
        self._H = self._A.T @ self._A
        self._pattern_cache: dict[tuple, np.ndarray] = {}
        self._pattern_hits: dict[tuple, int] = {}
        # Bounds of each axis value: pos weight <= 1, neg weight <= 1.
        self._lo = np.array([-a.neg_scale if a.neg is not None else 0.0 for a in self._axes])
        self._hi = np.ones(len(self._axes))

    def _pair_opposites(self) -> list[_Axis]:
        m = self.matrix
        used: set[int] = set()
        axes = []
        for i in range(m.shape[1]):
            if i in used or self.shapes[i] in self.no_inverse:
                continue
            partner = None
            for j in range(i + 1, m.shape[1]):
                if j in used:
                    continue
                c = -m[:, j] @ m[:, i] / (m[:, i] @ m[:, i])
                if c > 0 and np.allclose(m[:, j], -c * m[:, i], rtol=1e-12, atol=1e-9):
                    partner = (j, c)
                    break
            if partner is None:
                axes.append(_Axis(i, None, 0.0))
            else:
                used.add(partner[0])
                axes.append(_Axis(i, partner[0], partner[1]))
            used.add(i)
        return axes

    @property
    def rank(self) -> int:
        """Rank of the axis matrix (= number of axes when the table is well-formed)."""
        return int(np.linalg.matrix_rank(self._A))

    @property
    def n_axes(self) -> int:
        return len(self._axes)

    # -- ARKit -> FAP
    def to_fap(self, weights: Mapping[str, float] | np.ndarray, *, mirror: bool = False
               ) -> tuple[np.ndarray, np.ndarray]:
        """FAP values (float64 (68,), FAP units) and driven mask (bool (68,)) of ARKit weights.

        Weights outside 0..1 are clipped (ARKit's range); unknown names raise ``ConfigError``.
        """
        w = self.weights_array(weights)
        if mirror:
            w = w[self._mirror]
        return self.matrix @ np.clip(w, 0.0, 1.0), self.covered.copy()

    # -- FAP -> ARKit
    def from_fap(self, values: np.ndarray, driven: np.ndarray | None = None, *,
                 mirror: bool = False) -> np.ndarray:
        """ARKit weights (float64 (52,) or (n, 52), each 0..1) for FAP values (68,) or (n, 68).

        Undriven FAPs count as 0 (the rest pose). The solve minimises the
        row-scaled residual ``|D (M w - f)|`` with every weight in 0..1 (opposite
        pairs share one signed unknown, so one side is always 0).
        """
        f = np.asarray(values, dtype=np.float64)
        single = f.ndim == 1
        f = np.atleast_2d(f)
        if f.shape[1] != N_FAPS:
            raise ValueError(f"FAP values need {N_FAPS} columns (index = FAP number - 1), "
                             f"got shape {f.shape}")
        if driven is not None:
            f = np.where(np.atleast_2d(np.asarray(driven, dtype=bool)), f, 0.0)
        b = f * self._row_w
        x = b @ self._pinv.T
        bad = np.flatnonzero(np.any((x < self._lo - 1e-12) | (x > self._hi + 1e-12), axis=1))
        if bad.size:
            x[bad] = self._bounded_rows(b[bad])
        out = np.zeros((f.shape[0], len(self.shapes)))
        for k, ax in enumerate(self._axes):
            out[:, ax.pos] = np.clip(x[:, k], 0.0, 1.0)
            if ax.neg is not None:
                out[:, ax.neg] = np.clip(-x[:, k] / ax.neg_scale, 0.0, 1.0)
        if mirror:
            out = out[:, self._mirror]
        return out[0] if single else out

    def _bounded_rows(self, b: np.ndarray) -> np.ndarray:
        """``_bounded`` for many rows at once, by active-set patterns.

        The optimum is unique (the axis matrix has full rank), and for a known
        pattern (which unknowns sit at which bound) it is one linear solve, so
        every row is first tried against the patterns seen before, all rows at
        once, and kept when the KKT conditions hold; only the rest run BVLS, one
        at a time, each adding its pattern. Speech uses a few dozen patterns.
        """
        H, lo, hi = self._H, self._lo, self._hi
        G = b @ self._A                       # rows of A^T b
        x = np.zeros((len(b), len(lo)))
        todo = np.ones(len(b), bool)
        tol = 1e-9

        def inverse(pat: tuple, free: np.ndarray) -> np.ndarray:
            inv = self._pattern_cache.get(pat)
            if inv is None:
                inv = self._pattern_cache[pat] = np.linalg.inv(H[np.ix_(free, free)])
            return inv

        def try_pattern(pat: tuple, rows: np.ndarray) -> None:
            code = np.array(pat)
            free = code == 0
            xb = np.where(code < 0, lo, hi)[~free]
            cand = np.empty((len(rows), len(lo)))
            cand[:, ~free] = xb
            if free.any():
                rhs = G[rows][:, free] - xb @ H[np.ix_(~free, free)]
                cand[:, free] = rhs @ inverse(pat, free)
            else:
                self._pattern_cache.setdefault(pat, np.zeros((0, 0)))
            grad = G[rows] - cand @ H        # descent direction at the candidate
            ok = np.all((cand[:, free] >= lo[free] - tol) & (cand[:, free] <= hi[free] + tol), axis=1)
            ok &= np.all(grad[:, code < 0] <= tol, axis=1) & np.all(grad[:, code > 0] >= -tol, axis=1)
            hit = rows[ok]
            x[hit] = np.clip(cand[ok], lo, hi)
            todo[hit] = False
            self._pattern_hits[pat] = self._pattern_hits.get(pat, 0) + len(hit)

        # most used patterns first: they settle most rows, so later tries are small
        for pat in sorted(self._pattern_cache, key=lambda p_: -self._pattern_hits.get(p_, 0)):
            rows = np.flatnonzero(todo)
            if not rows.size:
                break
            try_pattern(pat, rows)
        prev = None
        while todo.any():
            r = int(np.flatnonzero(todo)[0])
            x[r] = prev = self._bounded(b[r], prev)
            todo[r] = False
            pat = tuple(int(c) for c in np.where(prev <= lo + 1e-12, -1, np.where(prev >= hi - 1e-12, 1, 0)))
            try_pattern(pat, np.flatnonzero(todo))  # also caches the pattern
        if len(self._pattern_cache) > 512:  # keep memory bounded on odd streams
            self._pattern_cache.clear()
            self._pattern_hits.clear()
        return x

    def _bounded(self, b: np.ndarray, x0: np.ndarray | None = None) -> np.ndarray:
        """Box-constrained least squares (Stark & Parker's BVLS) on the normal
        equations ``H x = g`` (43 unknowns, so each solve is a small dense one):
        free variables are solved exactly, a step that would leave the box stops
        at the first bound, and the variable whose gradient most wants back in
        is released until the KKT conditions hold. *x0* warm-starts it (the
        previous frame's answer: consecutive frames share most of the active set)."""
        H, lo, hi = self._H, self._lo, self._hi
        g0 = self._A.T @ b
        x = np.clip(self._pinv @ b if x0 is None else x0, lo, hi)
        free = (x > lo) & (x < hi)
        tol = 1e-10
        for _ in range(10 * len(x)):
            for _ in range(len(x) + 1):  # solve on the free set, stepping back into the box
                if not free.any():
                    break
                fi = np.flatnonzero(free)
                rhs = g0[fi] - H[np.ix_(fi, ~free)] @ x[~free]
                try:
                    z = np.linalg.solve(H[np.ix_(fi, fi)], rhs)
                except np.linalg.LinAlgError:
                    z = np.linalg.lstsq(H[np.ix_(fi, fi)], rhs, rcond=None)[0]
                xf, lf, hf = x[fi], lo[fi], hi[fi]
                out = (z < lf) | (z > hf)
                if not out.any():
                    x[fi] = z
                    break
                bound = np.where(z < lf, lf, hf)
                alpha = np.min((bound[out] - xf[out]) / (z[out] - xf[out]))
                x[fi] = np.clip(xf + alpha * (z - xf), lf, hf)
                at_lo, at_hi = x[fi] <= lf + tol, x[fi] >= hf - tol
                x[fi[at_lo]] = lf[at_lo]
                x[fi[at_hi]] = hf[at_hi]
                free[fi[at_lo | at_hi]] = False
            g = g0 - H @ x  # descent direction of the cost
            want = np.where(~free & (x <= lo) & (g > tol), g, 0.0) \
                + np.where(~free & (x >= hi) & (g < -tol), -g, 0.0)
            if not want.any():
                break
            free[int(np.argmax(want))] = True
        return np.clip(x, lo, hi)

    def weights_array(self, weights: Mapping[str, float] | np.ndarray) -> np.ndarray:
        """A (52,) float64 array from a name -> weight mapping or an array."""
        if isinstance(weights, Mapping):
            w = np.zeros(len(self.shapes))
            for name, value in weights.items():
                try:
                    w[self._index[name]] = float(value)
                except KeyError:
                    raise ConfigError(f"{name!r} is not an ARKit blendshape name") from None
            return w
        w = np.asarray(weights, dtype=np.float64)
        if w.shape != (len(self.shapes),):
            raise ValueError(f"ARKit weights need {len(self.shapes)} values, got shape {w.shape}")
        return w


def _mirror_name(name: str) -> str:
    if name.endswith("Left"):
        return name[:-4] + "Right"
    if name.endswith("Right"):
        return name[:-5] + "Left"
    return name


@lru_cache(maxsize=1)
def arkit_map() -> ArkitMap:
    """The shipped ARKit table (loaded once)."""
    return ArkitMap()


def _frame_values(frame: Any) -> tuple[np.ndarray, np.ndarray | None]:
    if hasattr(frame, "fap_values") and hasattr(frame, "driven"):
        return frame.fap_values().astype(np.float64), frame.driven()
    if isinstance(frame, Mapping):
        v = np.zeros(N_FAPS)
        for n, x in frame.items():
            v[fap(n).index] = float(x)
        return v, None
    return np.asarray(frame, dtype=np.float64), None


def fap_to_arkit(frame: Any, driven: np.ndarray | None = None, *, mirror: bool = False
                 ) -> dict[str, float]:
    """ARKit weights (0..1, all 52 names) for one frame.

    Parameters
    ----------
    frame : a wire ``Frame`` (its mask says what is driven), ``{fap: value}``
        (FAP number or name -> FAP units), or a (68,) array (index = FAP - 1).
    driven : bool (68,) for an array input; undriven FAPs count as 0.
    mirror : swap Left/Right names (for trackers that report the mirrored image).
    """
    values, mask = _frame_values(frame)
    w = arkit_map().from_fap(values, driven if driven is not None else mask, mirror=mirror)
    return {s: float(x) for s, x in zip(ARKIT_SHAPES, w)}


def arkit_to_fap(weights: Mapping[str, float] | np.ndarray, *, mirror: bool = False
                 ) -> tuple[np.ndarray, np.ndarray]:
    """FAP values (int32 (68,), rounded FAP units) and the driven mask for ARKit weights.

    The mask marks every FAP some ARKit shape moves, so a frame built from it
    (``wire.make_frame(fap=values, driven=mask)``) leaves the others to the consumer.
    """
    values, mask = arkit_map().to_fap(weights, mirror=mirror)
    return np.rint(values).astype(np.int32), mask


# ------------------------------------------------------------------ visemes

VRM_PRESETS: tuple[str, ...] = ("aa", "ih", "ou", "ee", "oh")
N_AZURE = 22  # Azure viseme ids 0..21 (the SAPI viseme set)


@dataclass(frozen=True)
class _Visemes:
    oculus: tuple[str, ...]           # index = MPEG-4 viseme
    oculus_index: Mapping[str, int]   # name or alias -> MPEG-4
    to_azure: tuple[int, ...]
    vrm: tuple[Mapping[str, float], ...]
    vrm_index: Mapping[str, int]      # VRM 1.0 or 0.x preset -> MPEG-4 viseme


@lru_cache(maxsize=1)
def _visemes() -> _Visemes:
    t = load_table("visemes.toml", name="visemes")
    path = t["_path"]
    rows = sorted(t.get("viseme", []), key=lambda r: r.get("mpeg4", -1))
    if [r.get("mpeg4") for r in rows] != [v[0] for v in VISEMES]:
        raise FileFormatError("viseme rows must cover MPEG-4 visemes 0..14 once each", path=path)
    presets = tuple(t.get("vrm_presets", ()))
    if presets != VRM_PRESETS:
        raise FileFormatError(f"vrm_presets: expected {list(VRM_PRESETS)}, got {list(presets)}",
                              path=path)
    vrm = []
    for r in rows:
        for k, x in r.get("vrm", {}).items():
            if k not in VRM_PRESETS or not 0.0 <= float(x) <= 1.0:
                raise FileFormatError(f"viseme {r['mpeg4']}: vrm.{k} = {x!r} (presets "
                                      f"{', '.join(VRM_PRESETS)}, weights 0..1)", path=path)
        vrm.append({k: float(x) for k, x in r.get("vrm", {}).items()})
    oculus = tuple(r["oculus"] for r in rows)
    oidx = {n: i for i, n in enumerate(oculus)}
    for alias, target in t.get("oculus_aliases", {}).items():
        oidx[alias] = oidx[target]
    vidx: dict[str, int] = {}
    for i, w in enumerate(vrm):
        if len(w) == 1 and next(iter(w.values())) == 1.0:
            vidx[next(iter(w))] = i
    for p, p0 in t.get("vrm0_presets", {}).items():
        vidx[p0] = vidx[p]
    to_az = tuple(int(r["azure"]) for r in rows)
    for i, a in enumerate(to_az):
        if not 0 <= a < N_AZURE:
            raise FileFormatError(f"viseme {i}: azure = {a} is not an Azure viseme id 0..21",
                                  path=path)
    return _Visemes(oculus, oidx, to_az, tuple(vrm), vidx)


@lru_cache(maxsize=1)
def azure_visemes() -> tuple[Mapping[str, Any], ...]:
    """The 22 rows of ``azure_visemes.toml`` (index = Azure viseme id), each with ``mpeg4``."""
    t = load_table("azure_visemes.toml")
    path = t["_path"]
    rows = t.get("viseme")
    if not isinstance(rows, list):
        raise FileFormatError("expected [[viseme]] tables", path=path)
    rows = sorted(rows, key=lambda r: r.get("id", -1))
    if [r.get("id") for r in rows] != list(range(N_AZURE)):
        raise FileFormatError("Azure viseme ids must be 0..21, once each", path=path)
    for r in rows:
        for key in ("mpeg4", "mpeg4_end"):
            m = r.get(key, 0 if key == "mpeg4_end" else None)
            if isinstance(m, bool) or not isinstance(m, int) or not 0 <= m <= 14:
                raise FileFormatError(f"viseme {r['id']}: {key} = {m!r} is not an MPEG-4 viseme "
                                      "0..14", path=path)
    return tuple(rows)


def _check_mpeg4(v: int) -> int:
    if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or not 0 <= v <= 14:
        raise ValueError(f"MPEG-4 viseme must be 0..14, got {v!r}")
    return int(v)


def mpeg4_to_oculus(viseme: int) -> str:
    """Oculus/Meta Lipsync viseme name (``sil``, ``PP`` ... ``ou``) of MPEG-4 viseme 0..14."""
    return _visemes().oculus[_check_mpeg4(viseme)]


def oculus_to_mpeg4(name: str) -> int:
    """MPEG-4 viseme of an Oculus name (``I``/``O``/``U`` accepted for ih/oh/ou)."""
    try:
        return _visemes().oculus_index[name]
    except KeyError:
        raise ValueError(f"{name!r} is not an Oculus viseme; known: "
                         f"{', '.join(_visemes().oculus)}") from None


def mpeg4_to_azure(viseme: int) -> int:
    """Azure viseme id (0..21) for MPEG-4 viseme 0..14."""
    return _visemes().to_azure[_check_mpeg4(viseme)]


def azure_to_mpeg4(azure_id: int) -> int:
    """MPEG-4 viseme (0..14) for an Azure viseme id (0..21); many-to-one."""
    if isinstance(azure_id, bool) or not isinstance(azure_id, (int, np.integer)) \
            or not 0 <= azure_id < N_AZURE:
        raise ValueError(f"Azure viseme id must be 0..{N_AZURE - 1}, got {azure_id!r}")
    return int(azure_visemes()[int(azure_id)]["mpeg4"])


def mpeg4_to_vrm(viseme: int) -> dict[str, float]:
    """VRM preset weights (only the nonzero ones) that show MPEG-4 viseme 0..14."""
    return dict(_visemes().vrm[_check_mpeg4(viseme)])


def viseme_to_vrm(viseme: Iterable[int]) -> dict[str, float]:
    """All five VRM weights for a FAP 1 triple ``[select1, select2, blend]``.

    MPEG-4: shape = blend/63 · V(select1) + (1 - blend/63) · V(select2).
    """
    s1, s2, blend = (int(x) for x in viseme)
    if not 0 <= blend <= 63:
        raise ValueError(f"viseme blend must be 0..63, got {blend}")
    a = blend / 63.0
    w1, w2 = mpeg4_to_vrm(s1), mpeg4_to_vrm(s2)
    return {p: a * w1.get(p, 0.0) + (1.0 - a) * w2.get(p, 0.0) for p in VRM_PRESETS}


def vrm_to_mpeg4(weights: Mapping[str, float]) -> tuple[int, int, int]:
    """FAP 1 triple ``(select1, select2, blend)`` for VRM preset weights.

    The two strongest vowels become select1/select2 with ``blend`` from their
    ratio; weights of VRM 0.x names (A, I, U, E, O) are accepted; all-zero
    means silence ``(0, 0, 0)``. A single vowel at any weight > 0 gives that
    vowel's viseme, so MPEG-4 vowel -> VRM -> MPEG-4 is the identity.
    """
    idx = _visemes().vrm_index
    score: dict[int, float] = {}
    for name, x in weights.items():
        if name not in idx:
            raise ValueError(f"{name!r} is not a VRM viseme preset; known: "
                             f"{', '.join(VRM_PRESETS)} (VRM 0.x: A, I, U, E, O)")
        if float(x) > 0:
            score[idx[name]] = score.get(idx[name], 0.0) + float(x)
    if not score:
        return (0, 0, 0)
    ranked = sorted(score.items(), key=lambda kv: (-kv[1], kv[0]))
    s1, x1 = ranked[0]
    if len(ranked) == 1:
        return (s1, s1, 63)
    s2, x2 = ranked[1]
    return (s1, s2, int(round(63 * x1 / (x1 + x2))))


def azure_to_fap1(azure_id: int) -> tuple[int, int, int]:
    """FAP 1 triple ``(select1, select2, blend)`` showing an Azure viseme id.

    A diphthong (ids 9 aw, 10 oy, 11 ay) is the half-way blend of its start and
    end visemes (``mpeg4``, ``mpeg4_end``); every other id is its viseme alone.
    """
    m = azure_to_mpeg4(azure_id)
    end = azure_visemes()[int(azure_id)].get("mpeg4_end")
    return (m, m, 63) if end is None else (m, int(end), 32)


def azure_to_oculus(azure_id: int) -> str:
    """Oculus viseme name for an Azure viseme id (through MPEG-4)."""
    return mpeg4_to_oculus(azure_to_mpeg4(azure_id))


def azure_to_vrm(azure_id: int) -> dict[str, float]:
    """All five VRM weights for an Azure viseme id (through its FAP 1 triple)."""
    return viseme_to_vrm(azure_to_fap1(azure_id))
