"""Fitting the FAP <-> ARKit table from paired data on the ICT face.

The pairs come from the two ways of driving the same mesh:

1. **FAP samples**: every FAP the table covers, alone, at 0.5 and 1.0 of its
   amplitude, both signs (the amplitude of a speech FAP is the 95th percentile
   of |value| over synthesized Czech and English speech; of the others, the
   largest magnitude the estimated table gave it, ``NOMINAL_AMPLITUDE``), plus FAP combinations: the
   frames of that speech (Czech and English sentences, ``fapstream.synthesize``).
2. **Rig target**: the spline rig (path a) deforms the ICT mesh for each sample
   (tongue FAPs zeroed: no ICT shape moves the tongue, path b moves it with the
   rig too; the eyeball meshes are left out for the same reason: ICT's eyeLook
   shapes move only the lids, path b turns the eyeballs the rig's way).
3. **Shape weights**: bounded least squares (``scipy.optimize.lsq_linear``,
   every weight in 0..1) for the ARKit weights whose ICT shapes reproduce that
   deformation, over every vertex either path moves (x, y, z in metres). The
   solve runs on the R factor of a QR of the shape matrix, so each sample costs
   a 51 x 51 problem.
4. **Table**: for each FAP row, ordinary least squares of the sampled FAP
   values on the weights of the shapes that the table lets move that FAP (the
   table's structure stays: which FAPs a shape moves is a definition, its
   magnitudes are what is fitted); left/right shapes are then averaged with
   their mirror images so the table stays mirror-symmetric.

``fit()`` returns the fitted matrix and a report: per FAP the residual (RMS
vertex distance in mm between path a and path b through the fitted table,
over the vertices that move, at the FAP's amplitude) and the best residual the
shapes allow (the bounded fit itself); per speech corpus the mouth-region RMS
between the paths. ``scripts/fit_arkit_table.py`` writes both into
``schemas/mappings/`` (``arkit.toml``, ``arkit_fit.json``).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from fapstream.fap import FAPS, N_FAPS, fap

__all__ = ["SPEECH", "speech_faps", "fit", "FitResult", "mirror_faps", "mouth_region", "AMPLITUDE_PERCENTILE"]

# Sentences whose frames are the FAP combinations (why these: every Czech and
# English vowel, bilabials, labiodentals, rounded and spread lips, tongue-tip consonants).
SPEECH = (
    ("cs", "Dobrý den, jak se máte? Přijďte zítra v osm hodin."),
    ("cs", "Můj bratr vozí ovoce, pivo a mléko do vesnice u lesa."),
    ("en", "The quick brown fox jumps over the lazy dog."),
    ("en", "Would you like a cup of warm milk before you leave?"),
)
AMPLITUDE_PERCENTILE = 95
# Amplitudes of the FAPs speech does not move (or barely): the largest magnitude the
# knowledge-set estimate of the table gave each FAP (a blink 1024 IRISD, gaze 25 degrees,
# brows 200-300 ENS ...), kept fixed here so a re-fit does not depend on the table it starts from.
NOMINAL_AMPLITUDE = {3: 1024, 4: 200, 5: 600, 6: 250, 7: 250, 8: 300, 9: 300, 10: 600, 11: 600, 12: 200,
                     13: 200, 14: 400, 15: 160, 16: 300, 17: 300, 18: 300, 19: 1024, 20: 1024, 21: 350,
                     22: 350, 23: 43633, 24: 43633, 25: 43633, 26: 43633, 31: 300, 32: 300, 33: 200,
                     34: 200, 35: 300, 36: 300, 37: 100, 38: 100, 39: 400, 40: 400, 41: 300, 42: 300,
                     45: 500, 51: 200, 52: 600, 53: 250, 54: 250, 55: 300, 56: 300, 57: 600, 58: 600,
                     59: 250, 60: 250, 61: 150, 62: 150, 63: 60}
MOUTH_RADIUS_MW = 0.75      # mouth region: skin within 0.75 mouth widths of the lips' centre
                            # (lips, chin, cheeks beside the mouth), lower teeth, tongue


# Entries fixed by definition, not fitted: MPEG-4 defines IRISD as the neutral lid opening, so
# close_t_*_eyelid = 1024 IS a closed eye, which ARKit's eyeBlink = 1 also is. (The region fit
# gives ~3400: the rig's lid zone moves less skin than ICT's blink, which is the rig's limit,
# not what the FAP means.)
PINNED = {("eyeBlinkLeft", 19): 1024.0, ("eyeBlinkRight", 20): 1024.0}


def speech_faps(sentences=SPEECH, fps: float = 25) -> dict[str, np.ndarray]:
    """{lang: (n, 68) FAP values} of synthesized speech, as a renderer reads them
    (undriven FAPs at rest, the tongue block mapped to FAPs 43-47 with the producer's gains)."""
    from fapstream import synthesize
    from fapstream.artic import TONGUE_PARAMS
    from fapstream.consumers.values import tongue_gains

    gains = tongue_gains(tuple(TONGUE_PARAMS))
    out: dict[str, list[np.ndarray]] = {}
    for lang, text in sentences:
        for fr in synthesize(text, lang=lang, fps=fps).frames:
            driven = fr.driven()
            f = fr.fap_values().astype(float) * driven
            f[:2] = 0.0
            if gains is not None and fr.tongue and not driven[42:47].any() and len(fr.tongue) == gains.shape[0]:
                f = f + np.asarray(fr.tongue, float) @ gains
            out.setdefault(lang, []).append(f)
    return {k: np.array(v) for k, v in out.items()}


def mirror_faps(vec: np.ndarray) -> np.ndarray:
    """A FAP vector seen in a mirror: l <-> r FAPs, sideways values flip unless the pair
    is defined mirror-symmetrically (stretch_l is "left", stretch_r "right")."""
    out = np.zeros_like(vec)
    for i in np.flatnonzero(vec):
        name = FAPS[i].name
        m = i + 1
        for a, b in (("_l_", "_r_"), ("_r_", "_l_"), ("_lm", "_rm"), ("_rm", "_lm")):
            if a in name:
                m = fap(name.replace(a, b)).number
                break
        d_n, d_m = FAPS[i].direction, FAPS[m - 1].direction
        sign = (1.0 if d_m != d_n else -1.0) if d_n in ("left", "right") else 1.0
        out[m - 1] = sign * vec[i]
    return out


def mouth_region(face) -> dict[str, np.ndarray]:
    """{mesh: vertex indices} of the mouth region (see ``MOUTH_RADIUS_MW``)."""
    fp = face.feature_points
    c = 0.5 * (np.asarray(fp["2.2"]) + np.asarray(fp["2.3"]))
    mw = fp["8.3"][0] - fp["8.4"][0]
    out = {}
    skin = face.skin
    V = face.meshes[skin][0]
    out[skin] = np.flatnonzero(np.linalg.norm(V - c, axis=1) < MOUTH_RADIUS_MW * mw)
    for role in ("lower_teeth", "tongue"):
        m = face.mesh_with_role(role)
        if m is not None:
            out[m] = np.arange(len(face.meshes[m][0]))
    return out


@dataclass
class FitResult:
    matrix: np.ndarray                       # (68, 52) fitted table
    fitted: np.ndarray                       # bool (52,): shapes whose column was fitted
    per_fap: dict[int, dict] = field(default_factory=dict)   # FAP -> {amplitude, residual_mm, best_mm, ...}
    speech: dict[str, dict] = field(default_factory=dict)    # lang -> {frames, mouth_rms_mm, ...}
    samples: int = 0
    notes: list[str] = field(default_factory=list)


class _Problem:
    """The shape matrix over the moving vertices, QR-factored once."""

    def __init__(self, arkit_face, rows: dict[str, np.ndarray]):
        self.af = arkit_face
        self.rows = rows
        blocks = []
        for mesh, idx in rows.items():
            D = arkit_face.expressions.delta(mesh)
            if D is None:
                blocks.append(np.zeros((idx.size * 3, arkit_face.to_ict.shape[1])))
                continue
            r3 = (idx[:, None] * 3 + np.arange(3)).ravel()
            blocks.append(np.asarray(D[r3] @ arkit_face.to_ict))
        self.A = np.vstack(blocks).astype(np.float64)            # (3N, 52)
        # shapes the face has (not tongueOut) and that FAP -> ARKit can use (not mouthLeft/Right,
        # marked inverse = false: their FAP vectors are mixes of the corner shapes')
        usable = np.array([s not in arkit_face.table.no_inverse for s in arkit_face.table.shapes])
        self.active = np.flatnonzero((np.abs(self.A).sum(0) > 0) & usable)
        self.Q, self.R = np.linalg.qr(self.A[:, self.active])

    def target(self, posed: dict[str, np.ndarray]) -> np.ndarray:
        rest = self.af._rest
        return np.concatenate([(posed[m][idx] - rest[m][idx]).ravel() for m, idx in self.rows.items()]
                              ).astype(np.float64)

    def solve(self, b: np.ndarray) -> tuple[np.ndarray, float]:
        from scipy.optimize import lsq_linear
        c = self.Q.T @ b
        res = lsq_linear(self.R, c, bounds=(0.0, 1.0), method="bvls")
        w = np.zeros(self.A.shape[1])
        w[self.active] = res.x
        r2 = max(float(b @ b - c @ c), 0.0) + float(np.sum((self.R @ res.x - c) ** 2))
        return w, r2


def _moved(a: dict, b: dict, rest: dict, rows: dict[str, np.ndarray], eps_m: float = 1e-4) -> dict:
    """The vertices of *rows* that either pose moves by more than 0.1 mm."""
    out = {}
    for m, idx in rows.items():
        da = np.linalg.norm(np.asarray(a[m][idx], float) - rest[m][idx], axis=1)
        db = np.linalg.norm(np.asarray(b[m][idx], float) - rest[m][idx], axis=1)
        out[m] = idx[(da > eps_m) | (db > eps_m)]
    return out


def _rms_mm(a: dict, b: dict, rows: dict[str, np.ndarray]) -> float:
    d2, n = 0.0, 0
    for m, idx in rows.items():
        if idx.size:
            d = (np.asarray(a[m][idx], float) - np.asarray(b[m][idx], float))
            d2 += float(np.sum(d * d))
            n += idx.size
    return 1000.0 * np.sqrt(d2 / max(n, 1))


def _moving_rows(af, samples: np.ndarray, threshold_m: float = 5e-5) -> dict[str, np.ndarray]:
    """Vertices (per mesh) that some shape or some rig sample moves by > 50 um."""
    moving = {m: np.zeros(len(V), bool) for m, V in af._rest.items()}
    for m in moving:
        D = af.expressions.delta(m)
        if D is not None:
            nz = np.abs(D).sum(1).A.ravel().reshape(-1, 3).sum(1) > threshold_m
            moving[m] |= nz
    for f in samples:
        posed = af.rig.deform(f)
        for m in moving:
            moving[m] |= np.linalg.norm(posed[m] - af._rest[m], axis=1) > threshold_m
    return {m: np.flatnonzero(v) for m, v in moving.items() if v.any()}


def fit(arkit_face=None, *, speech: dict[str, np.ndarray] | None = None, speech_stride: int = 2,
        progress=None) -> FitResult:
    """Fit the table on the ICT face (see the module docstring). ``speech_stride`` keeps
    every n-th speech frame as a combination sample."""
    from fapstream.mappings import ArkitMap

    from .arkit_face import TONGUE_FAPS, ArkitFace
    af = arkit_face if arkit_face is not None else ArkitFace()
    est: ArkitMap = af.table
    M0 = est.matrix
    speech = speech if speech is not None else speech_faps()
    tongue = np.zeros(N_FAPS, bool)
    tongue[[n - 1 for n in TONGUE_FAPS]] = True
    allsp = np.vstack(list(speech.values()))
    covered = est.covered & ~tongue
    amp = np.zeros(N_FAPS)
    for i in np.flatnonzero(covered):
        s = np.percentile(np.abs(allsp[:, i]), AMPLITUDE_PERCENTILE) if allsp.size else 0.0
        amp[i] = s if s >= 20 else NOMINAL_AMPLITUDE.get(i + 1, np.abs(M0[i]).max())
    # samples: single FAPs and speech frames (tongue zeroed)
    singles = []
    single_of = []
    for i in np.flatnonzero(covered):
        for k in (0.5, 1.0, -0.5, -1.0):
            f = np.zeros(N_FAPS)
            f[i] = k * amp[i]
            singles.append(f)
            single_of.append((i + 1, k))
    combo = np.vstack([v[::speech_stride] for v in speech.values()])
    combo = np.where(tongue, 0.0, combo)
    X = np.vstack([np.array(singles), combo])
    rows = _moving_rows(af, X[::7])
    for m in af.eye_meshes:
        rows.pop(m, None)
    prob = _Problem(af, rows)
    W = np.zeros((len(X), M0.shape[1]))
    best = np.zeros(len(X))
    posed_a = []
    for n, f in enumerate(X):
        pa = af.rig.deform(f)
        w, r2 = prob.solve(prob.target(pa))
        W[n] = w
        best[n] = 1000.0 * np.sqrt(r2 / max(sum(i.size for i in rows.values()), 1))
        if n < len(singles):
            posed_a.append(pa)
        if progress and n % 50 == 0:
            progress(f"{n}/{len(X)} samples")
    # ---- table rows: the sampled FAPs on the weights of the shapes allowed to move them
    M = M0.copy()
    fitted = np.zeros(M0.shape[1], bool)
    # An entry (FAP i, shape s) is fitted when the bounded fit used s (weight > 0.05) in at
    # least 2 of the samples that move FAP i; other entries keep the estimate.
    M = M0.copy()
    fitted_entry = np.zeros(M0.shape, bool)
    for i in range(N_FAPS):
        if not covered[i]:
            continue
        on = X[:, i] != 0
        S = np.flatnonzero((M0[i] != 0) & ((W[on] > 0.05).sum(0) >= 2))
        if not S.size:
            continue
        coef, *_ = np.linalg.lstsq(W[:, S], X[:, i], rcond=None)
        M[i, S] = coef
        fitted_entry[i, S] = True
    fitted = fitted_entry.any(0)
    # mirror symmetry: average each left shape with its right shape's mirror image
    shapes = est.shapes
    idx = {s: k for k, s in enumerate(shapes)}
    for s in shapes:
        if s.endswith("Left"):
            r = idx[s[:-4] + "Right"]
            l_ = idx[s]
            mean = 0.5 * (M[:, l_] + mirror_faps(M[:, r]))
            M[:, l_], M[:, r] = mean, mirror_faps(mean)
        elif not s.endswith("Right"):
            k = idx[s]
            M[:, k] = 0.5 * (M[:, k] + mirror_faps(M[:, k]))
    notes = []
    for (sname, fnum), val in PINNED.items():
        k = idx[sname]
        notes.append(f"{sname}: {FAPS[fnum - 1].name} = {val:.0f} by definition (the fit gave "
                     f"{M[fnum - 1, k]:.0f})")
        M[fnum - 1, k] = val
        fitted_entry[fnum - 1, k] = False
    fitted = fitted_entry.any(0)
    for k, s in enumerate(shapes):
        if not fitted[k]:
            notes.append(f"{s}: not fitted (no ICT shape, or never used by the bounded fit); estimate kept")
        elif np.sign(M[:, k] @ M0[:, k]) < 0:
            notes.append(f"{s}: the fit reverses the estimate's direction")
    result = FitResult(matrix=M, fitted=fitted, samples=len(X), notes=notes)
    result.fitted_entries = int(fitted_entry.sum())
    result.estimated_entries = int(((M0 != 0) & ~fitted_entry).sum())
    # ---- residuals per FAP through the fitted table (path b) against the rig (path a)
    table = _table_from_matrix(est, M)
    from .arkit_face import ArkitFace as _AF
    af_fit = _AF(af.face, table=table, rig=af.rig)
    for (fnum, k), f, pa, b in zip(single_of, singles, posed_a, best[:len(singles)]):
        if k != 1.0 and k != -1.0:
            continue
        pb = af_fit.deform(f)
        moved = _moved(pa, pb, af._rest, rows)
        r = _rms_mm(pa, pb, moved)
        d = result.per_fap.setdefault(fnum, {"name": FAPS[fnum - 1].name, "amplitude": float(amp[fnum - 1]),
                                              "unit": FAPS[fnum - 1].unit})
        wb, _ = prob.solve(prob.target(pa))
        pbest = af_fit.pose_weights(af.to_ict @ wb)
        d["+" if k > 0 else "-"] = {"residual_mm": round(r, 3), "best_mm": round(_rms_mm(pa, pbest, moved), 3),
                                    "motion_mm": round(_rms_mm(pa, af._rest, moved), 3)}
    region = mouth_region(af.face)
    for lang, frames in speech.items():
        errs, errs0 = [], []
        for f in frames:
            pa = af.rig.deform(f)
            pb = af_fit.deform(f)
            pb0 = af.deform(f)
            errs.append(_rms_mm(pa, pb, region) ** 2)
            errs0.append(_rms_mm(pa, pb0, region) ** 2)
        result.speech[lang] = {"frames": int(len(frames)), "mouth_rms_mm": round(float(np.sqrt(np.mean(errs))), 3),
                               "mouth_rms_mm_table_before": round(float(np.sqrt(np.mean(errs0))), 3)}
    return result


def _table_from_matrix(est, M: np.ndarray):
    """An ArkitMap with matrix *M* (same shapes and ``inverse = false`` marks as *est*)."""
    from fapstream.mappings import ArkitMap
    rows = []
    for k, s in enumerate(est.shapes):
        faps = {FAPS[i].name: float(M[i, k]) for i in np.flatnonzero(M[:, k])}
        row = {"name": s, "faps": faps}
        if s in est.no_inverse:
            row["inverse"] = False
        rows.append(row)
    return ArkitMap({"shape": rows, "_path": "<fitted>"})
