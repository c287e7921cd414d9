"""Stage 3 of the pipeline: articulatory tracks -> MPEG-4 FAP frames (DESIGN §4, §6).

``Utterance -> ArticTrack (fapstream.coart) -> Frame (here) -> Consumer``.

``GAINS`` is the one table of the mapping: (parameter, FAP, gain in FAPU per
normalised unit). A frame's FAP vector is ``rint(G · artic)``; the mask
drives every FAP the table names (a zero value is "held at rest by this
producer", not "undriven") plus bit 1 for the viseme. FAP 1 is filled from
the current and the next phone: ``[viseme(current), viseme(next), blend]``
with blend = 63 at the segment start falling to 0 at its end (shape =
blend/63·V(current) + (1 − blend/63)·V(next)).

Sign conventions (fapstream.fap): FAP 4/8/9/51/55/56 move the upper lip
*down*, 5/10/11/52/57/58 move the lower lip *up*, 3 opens the jaw (down).
``lip_open`` is the total aperture: it opens the upper lip by 30 % and the
lower by 70 % of its span; the jaw's own drag of the lower lip is cancelled
inside the lower-lip FAPs (``JAW_AT_LOWER_LIP``), so ``lip_open = 0`` means
touching lips at any jaw opening (DESIGN §4).
"""
from __future__ import annotations

import time
from typing import Callable

import msgspec
import numpy as np

from .artic import ARTIC_PARAMS, TONGUE_PARAMS
from .fap import N_FAPS
from .phones import info
from .utterance import Utterance
from .wire import Frame, pack_mask
from .coart.track import ArticTrack

__all__ = ["GAINS", "JAW_OPEN_FAPU", "JAW_AT_LOWER_LIP", "LIP_SPAN_FAPU", "DRIVEN", "gain_matrix",
           "fap_values", "visemes", "artic_to_frames"]

JAW_OPEN_FAPU = 700.0    # jaw = 1: chin down 700 MNS units = 0.68 MNS0 (~20 mm on an adult face)
JAW_AT_LOWER_LIP = 0.8   # the lower lip sits at ~80 % of the chin's distance from the hinge
LIP_SPAN_FAPU = 1000.0   # lip_open = 1: inner aperture ~1 MNS0 (~25-30 mm)
_UP, _LO = 0.3, 0.7      # share of the aperture taken by the upper / lower lip
_MID, _SIDE = 1.0, 0.9   # mid-lip vs the lm/rm points between middle and corner

GAINS: tuple[tuple[str, int, float], ...] = (
    ("jaw", 3, JAW_OPEN_FAPU),
    ("jaw", 14, 40.0),  # a little forward thrust comes with opening
    # the jaw drags the lower lip down; cancel it so lip_open alone sets the aperture
    *(("jaw", f, JAW_AT_LOWER_LIP * JAW_OPEN_FAPU * w)
      for f, w in ((5, _MID), (10, _SIDE), (11, _SIDE), (52, _MID), (57, _SIDE), (58, _SIDE))),
    *(("lip_open", f, -_UP * LIP_SPAN_FAPU * w)
      for f, w in ((4, _MID), (8, _SIDE), (9, _SIDE), (51, _MID), (55, _SIDE), (56, _SIDE))),
    *(("lip_open", f, -_LO * LIP_SPAN_FAPU * w)
      for f, w in ((5, _MID), (10, _SIDE), (11, _SIDE), (52, _MID), (57, _SIDE), (58, _SIDE))),
    ("lip_open", 18, -60.0),  # the chin drops a little with opening, rises when pressed
    # spread pulls the corners outward (6 left, 7 right are both "outward" positive)
    ("lip_width", 6, 150.0), ("lip_width", 7, 150.0),
    ("lip_width", 53, 150.0), ("lip_width", 54, 150.0),
    ("lip_width", 12, 40.0), ("lip_width", 13, 40.0),  # spread lifts the corners slightly
    ("lip_width", 59, 40.0), ("lip_width", 60, 40.0),
    ("protrusion", 16, 300.0), ("protrusion", 17, 300.0),
    # rounding draws the corners in as the lips push forward (orbicularis oris): at /u/
    # (lip_width -0.8, protrusion 0.8) the corners come in by 120 + 48 MW, a mouth ~0.7 of
    # its rest width, where width alone left it at ~0.8 (issue 16's pixel check)
    ("protrusion", 6, -60.0), ("protrusion", 7, -60.0),
    ("protrusion", 53, -60.0), ("protrusion", 54, -60.0),
    # upper_lip raises the upper lip and, by as much, the lower one: lip_open stays the
    # total aperture whatever the other parameters do
    *(("upper_lip", f, -150.0 * w) for f, w in ((4, _MID), (8, _SIDE), (9, _SIDE),
                                                 (51, _MID), (55, _SIDE), (56, _SIDE))),
    *(("upper_lip", f, 150.0 * w) for f, w in ((5, _MID), (10, _SIDE), (11, _SIDE),
                                                (52, _MID), (57, _SIDE), (58, _SIDE))),
    # tuck: the lower lip rolls in (outer edge up) and back under the upper teeth
    ("lower_lip_tuck", 52, 150.0), ("lower_lip_tuck", 57, 120.0), ("lower_lip_tuck", 58, 120.0),
    ("lower_lip_tuck", 16, -250.0),
    ("tongue_tip_height", 44, 400.0),
    ("tongue_tip_advance", 45, 300.0),
    ("tongue_body_height", 46, 300.0),
    ("tongue_groove", 47, 30000.0),  # AU: 1 unit = 0.3 rad of roll
    # held at rest by this producer (speech is symmetric): jaw shift, tongue-tip shift
    ("jaw", 15, 0.0), ("tongue_width", 43, 0.0),
)


def gain_matrix(names=ARTIC_PARAMS) -> np.ndarray:
    """(len(names), 68) float64: row = parameter, column = FAP slot."""
    idx = {n: i for i, n in enumerate(names)}
    G = np.zeros((len(names), N_FAPS))
    for param, fap_no, g in GAINS:
        if param in idx:
            G[idx[param], fap_no - 1] += g
    return G


DRIVEN = tuple(sorted({f for _, f, _ in GAINS}))
_G = gain_matrix()
_MASK = pack_mask([1, *DRIVEN])
_TONGUE_COLS = [ARTIC_PARAMS.index(p) for p in TONGUE_PARAMS]


def fap_values(values: np.ndarray, names=ARTIC_PARAMS) -> np.ndarray:
    """(n, 68) int32 FAP vectors for (n, P) artic values."""
    G = _G if tuple(names) == ARTIC_PARAMS else gain_matrix(names)
    return np.rint(np.asarray(values) @ G).astype("<i4")


def visemes(utt: Utterance | None, t_ns: np.ndarray) -> tuple[np.ndarray, list[str | None]]:
    """FAP 1 ``[select1, select2, blend]`` per frame (n, 3) and each frame's phone."""
    n = len(t_ns)
    out = np.zeros((n, 3), dtype=np.int64)
    out[:, 2] = 63
    if utt is None or not utt.segments:
        return out, [None] * n
    segs = utt.segments
    starts = np.array([s.start_ns for s in segs], dtype=np.int64)
    durs = np.array([s.dur_ns for s in segs], dtype=np.int64)
    vis = np.array([info(utt.lang, s.phone).viseme for s in segs], dtype=np.int64)
    k = np.clip(np.searchsorted(starts, t_ns, side="right") - 1, 0, len(segs) - 1)
    inside = (t_ns >= starts[k]) & (t_ns < starts[k] + durs[k])
    nxt = np.minimum(k + 1, len(segs) - 1)
    prog = np.clip((t_ns - starts[k]) / np.maximum(durs[k], 1), 0.0, 1.0)
    out[:, 0] = np.where(inside, vis[k], 0)
    out[:, 1] = np.where(inside & (k + 1 < len(segs)), vis[nxt], 0)
    out[:, 2] = np.where(inside, np.rint(63 * (1 - prog)), 63)
    phones = [segs[i].phone if ok else None for i, ok in zip(k.tolist(), inside.tolist())]
    return out, phones


def artic_to_frames(track: ArticTrack, *, stream: str = "default", utt: int = 0, seq0: int = 0,
                    start_pts_ns: int = 0, wall_clock: Callable[[], int] = time.time_ns,
                    phones: Utterance | None = None) -> list[Frame]:
    """Wire frames for a track.

    Parameters
    ----------
    track : ArticTrack
        Its ``t_ns`` become the frames' ``t_ns``; ``pts_ns = start_pts_ns + t_ns``.
    stream, utt, seq0 : frame identity; frame *k* gets ``seq = seq0 + k``.
    wall_clock : callable returning ns, called once per frame for ``wall_ns``.
    phones : Utterance or None
        Gives each frame its ``phone`` and FAP 1 viseme from the segment it falls
        in (and the next one); None (e.g. a cancel ramp) sends the neutral viseme.
    """
    if tuple(track.names) != ARTIC_PARAMS:
        track = _full(track)
    faps = fap_values(track.values)
    vis, ph = visemes(phones, track.t_ns)
    artic = track.values.tolist()
    tongue = track.values[:, _TONGUE_COLS].tolist()
    t_list = track.t_ns.tolist()
    vis_l = vis.tolist()
    out = []
    unset = msgspec.UNSET
    for k in range(len(track)):
        out.append(Frame(v=1, stream=stream, utt=utt, seq=seq0 + k, t_ns=t_list[k],
                         pts_ns=start_pts_ns + t_list[k], wall_ns=wall_clock(),
                         fap=faps[k].tobytes(), mask=_MASK, viseme=vis_l[k],
                         expression=[0, 0, 0, 0], tongue=tongue[k], artic=artic[k],
                         phone=ph[k] if ph[k] is not None else unset))
    return out


def _full(track: ArticTrack) -> ArticTrack:
    vals = np.zeros((len(track), len(ARTIC_PARAMS)))
    for j, n in enumerate(track.names):
        vals[:, ARTIC_PARAMS.index(n)] = track.values[:, j]
    return ArticTrack(ARTIC_PARAMS, vals, track.fps, track.t_ns)
