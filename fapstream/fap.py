"""The MPEG-4 face model as data: the 68 FAPs, the feature points, visemes,
expressions and the FAP units (FAPU).

Every fact is written once, in the literal tables below; lookups are derived.
Sources are in ``shared/reference/mpeg4.md`` (§1-4) and, for feature-point
descriptions MPEG-4 implementations leave out, ``shared/reference/candide3.md``.

Coordinates are head-centred: +x is the face's own left, +y up, +z forward
(out of the face). A FAP value *v* moves its feature point by *v* × FAPU along
the FAP's positive direction, or rotates by *v* × 1e-5 rad (AU).

The I/P ranges are the *quantiser* defaults of the reference codec, informative
only: real files exceed them, so readers warn (``check_range``) and never reject.

Next: ``fapstream.wire`` (how frames of these values travel) and
``fapstream.adapters.fapfile`` (ASCII ``.fap`` files).
"""
from __future__ import annotations

import math
import warnings
from dataclasses import dataclass
from typing import Mapping

__all__ = [
    "FAP", "FAPS", "N_FAPS", "FeaturePoint", "FEATURE_POINTS", "VISEMES", "EXPRESSIONS",
    "FAPU_NAMES", "FAPU_RULES", "AU_RAD", "FapRangeWarning", "fap", "feature_point",
    "compute_fapu", "check_range", "DIRECTION_VECTORS", "GROUPS",
]

N_FAPS = 68
AU_RAD = 1e-5  # one angular unit in radians

# (number, name, group, unit, bidirectional, positive direction, feature point,
#  quantiser step QP, I-frame range, P-frame range, description)
# Units: MNS/MW/ENS/ES/IRISD are FAPU (X0/1024), AU is 1e-5 rad, "na" for FAP 1-2.
# FAP 47 tongue_roll acts on 6.3 and 6.4 (both tongue sides); listed with 6.3.
_FAP_ROWS = (
    (1, "viseme", 1, "na", None, "na", None, 1, None, None, "FAP 1 – viseme (§4.1)"),
    (2, "expression", 1, "na", None, "na", None, 1, None, None, "FAP 2 – expression (§4.2)"),
    (3, "open_jaw", 2, "MNS", False, "down", "2.1", 4, 1080, 360, "Vertical jaw displacement (does not affect mouth opening)"),
    (4, "lower_t_midlip", 2, "MNS", True, "down", "2.2", 2, 600, 180, "Vertical top middle inner lip displacement"),
    (5, "raise_b_midlip", 2, "MNS", True, "up", "2.3", 2, 1860, 600, "Vertical bottom middle inner lip displacement"),
    (6, "stretch_l_cornerlip", 2, "MW", True, "left", "2.4", 2, 600, 180, "Horizontal displacement of left inner lip corner"),
    (7, "stretch_r_cornerlip", 2, "MW", True, "right", "2.5", 2, 600, 180, "Horizontal displacement of right inner lip corner"),
    (8, "lower_t_lip_lm", 2, "MNS", True, "down", "2.6", 2, 600, 180, "Vertical displacement of midpoint between left corner and middle of top inner lip"),
    (9, "lower_t_lip_rm", 2, "MNS", True, "down", "2.7", 2, 600, 180, "… right corner and middle of top inner lip"),
    (10, "raise_b_lip_lm", 2, "MNS", True, "up", "2.8", 2, 1860, 600, "… left corner and middle of bottom inner lip"),
    (11, "raise_b_lip_rm", 2, "MNS", True, "up", "2.9", 2, 1860, 600, "… right corner and middle of bottom inner lip"),
    (12, "raise_l_cornerlip", 2, "MNS", True, "up", "2.4", 2, 600, 180, "Vertical displacement of left inner lip corner"),
    (13, "raise_r_cornerlip", 2, "MNS", True, "up", "2.5", 2, 600, 180, "Vertical displacement of right inner lip corner"),
    (14, "thrust_jaw", 2, "MNS", False, "forward", "2.1", 1, 600, 180, "Depth displacement of jaw"),
    (15, "shift_jaw", 2, "MW", True, "right", "2.1", 1, 1080, 360, "Side to side displacement of jaw"),
    (16, "push_b_lip", 2, "MNS", True, "forward", "2.3", 1, 1080, 360, "Depth displacement of bottom middle lip"),
    (17, "push_t_lip", 2, "MNS", True, "forward", "2.2", 1, 1080, 360, "Depth displacement of top middle lip"),
    (18, "depress_chin", 2, "MNS", True, "up", "2.10", 1, 420, 180, "Upward and compressing movement of the chin (like in sadness)"),
    (19, "close_t_l_eyelid", 3, "IRISD", True, "down", "3.1", 1, 1080, 600, "Vertical displacement of top left eyelid"),
    (20, "close_t_r_eyelid", 3, "IRISD", True, "down", "3.2", 1, 1080, 600, "Vertical displacement of top right eyelid"),
    (21, "close_b_l_eyelid", 3, "IRISD", True, "up", "3.3", 1, 600, 240, "Vertical displacement of bottom left eyelid"),
    (22, "close_b_r_eyelid", 3, "IRISD", True, "up", "3.4", 1, 600, 240, "Vertical displacement of bottom right eyelid"),
    (23, "yaw_l_eyeball", 3, "AU", True, "left", "3.5", 128, 1200, 420, "Horizontal orientation of left eyeball"),
    (24, "yaw_r_eyeball", 3, "AU", True, "left", "3.6", 128, 1200, 420, "Horizontal orientation of right eyeball"),
    (25, "pitch_l_eyeball", 3, "AU", True, "down", "3.5", 128, 900, 300, "Vertical orientation of left eyeball"),
    (26, "pitch_r_eyeball", 3, "AU", True, "down", "3.6", 128, 900, 300, "Vertical orientation of right eyeball"),
    (27, "thrust_l_eyeball", 3, "ES", True, "forward", "3.5", 1, 600, 180, "Depth displacement of left eyeball"),
    (28, "thrust_r_eyeball", 3, "ES", True, "forward", "3.6", 1, 600, 180, "Depth displacement of right eyeball"),
    (29, "dilate_l_pupil", 3, "IRISD", True, "growing", "3.5", 1, 420, 120, "Dilation of left pupil"),
    (30, "dilate_r_pupil", 3, "IRISD", True, "growing", "3.6", 1, 420, 120, "Dilation of right pupil"),
    (31, "raise_l_i_eyebrow", 4, "ENS", True, "up", "4.1", 2, 900, 360, "Vertical displacement of left inner eyebrow"),
    (32, "raise_r_i_eyebrow", 4, "ENS", True, "up", "4.2", 2, 900, 360, "Vertical displacement of right inner eyebrow"),
    (33, "raise_l_m_eyebrow", 4, "ENS", True, "up", "4.3", 2, 900, 360, "Vertical displacement of left middle eyebrow"),
    (34, "raise_r_m_eyebrow", 4, "ENS", True, "up", "4.4", 2, 900, 360, "Vertical displacement of right middle eyebrow"),
    (35, "raise_l_o_eyebrow", 4, "ENS", True, "up", "4.5", 2, 900, 360, "Vertical displacement of left outer eyebrow"),
    (36, "raise_r_o_eyebrow", 4, "ENS", True, "up", "4.6", 2, 900, 360, "Vertical displacement of right outer eyebrow"),
    (37, "squeeze_l_eyebrow", 4, "ES", True, "right", "4.1", 1, 900, 300, "Horizontal displacement of left eyebrow"),
    (38, "squeeze_r_eyebrow", 4, "ES", True, "left", "4.2", 1, 900, 300, "Horizontal displacement of right eyebrow"),
    (39, "puff_l_cheek", 5, "ES", True, "left", "5.1", 2, 900, 300, "Horizontal displacement of left cheek"),
    (40, "puff_r_cheek", 5, "ES", True, "right", "5.2", 2, 900, 300, "Horizontal displacement of right cheek"),
    (41, "lift_l_cheek", 5, "ENS", False, "up", "5.3", 2, 600, 180, "Vertical displacement of left cheek"),
    (42, "lift_r_cheek", 5, "ENS", False, "up", "5.4", 2, 600, 180, "Vertical displacement of right cheek"),
    (43, "shift_tongue_tip", 6, "MW", True, "right", "6.1", 1, 1080, 420, "Horizontal displacement of tongue tip"),
    (44, "raise_tongue_tip", 6, "MNS", True, "up", "6.1", 1, 1080, 420, "Vertical displacement of tongue tip"),
    (45, "thrust_tongue_tip", 6, "MW", True, "forward", "6.1", 1, 1080, 420, "Depth displacement of tongue tip"),
    (46, "raise_tongue", 6, "MNS", True, "up", "6.2", 1, 1080, 420, "Vertical displacement of tongue"),
    (47, "tongue_roll", 6, "AU", False, "concave upward", "6.3", 512, 1080, 420, "Rolling of the tongue into U shape"),
    (48, "head_pitch", 7, "AU", True, "down", "7.1", 170, 1860, 600, "Head pitch angle from top of spine"),
    (49, "head_yaw", 7, "AU", True, "left", "7.1", 170, 1860, 600, "Head yaw angle from top of spine"),
    (50, "head_roll", 7, "AU", True, "right", "7.1", 170, 1860, 600, "Head roll angle from top of spine"),
    (51, "lower_t_midlip_o", 8, "MNS", True, "down", "8.1", 2, 600, 180, "Vertical top middle outer lip displacement"),
    (52, "raise_b_midlip_o", 8, "MNS", True, "up", "8.2", 2, 1860, 600, "Vertical bottom middle outer lip displacement"),
    (53, "stretch_l_cornerlip_o", 8, "MW", True, "left", "8.3", 2, 600, 180, "Horizontal displacement of left outer lip corner"),
    (54, "stretch_r_cornerlip_o", 8, "MW", True, "right", "8.4", 2, 600, 180, "Horizontal displacement of right outer lip corner"),
    (55, "lower_t_lip_lm_o", 8, "MNS", True, "down", "8.5", 2, 600, 180, "… midpoint between left corner and middle of top outer lip"),
    (56, "lower_t_lip_rm_o", 8, "MNS", True, "down", "8.6", 2, 600, 180, "… right corner and middle of top outer lip"),
    (57, "raise_b_lip_lm_o", 8, "MNS", True, "up", "8.7", 2, 1860, 600, "… left corner and middle of bottom outer lip"),
    (58, "raise_b_lip_rm_o", 8, "MNS", True, "up", "8.8", 2, 1860, 600, "… right corner and middle of bottom outer lip"),
    (59, "raise_l_cornerlip_o", 8, "MNS", True, "up", "8.3", 2, 600, 180, "Vertical displacement of left outer lip corner"),
    (60, "raise_r_cornerlip_o", 8, "MNS", True, "up", "8.4", 2, 600, 180, "Vertical displacement of right outer lip corner"),
    (61, "stretch_l_nose", 9, "ENS", True, "left", "9.1", 1, 540, 120, "Horizontal displacement of left side of nose"),
    (62, "stretch_r_nose", 9, "ENS", True, "right", "9.2", 1, 540, 120, "Horizontal displacement of right side of nose"),
    (63, "raise_nose", 9, "ENS", True, "up", "9.3", 1, 680, 180, "Vertical displacement of nose tip"),
    (64, "bend_nose", 9, "ENS", True, "right", "9.3", 1, 900, 180, "Horizontal displacement of nose tip"),
    (65, "raise_l_ear", 10, "ENS", True, "up", "10.1", 1, 900, 240, "Vertical displacement of left ear"),
    (66, "raise_r_ear", 10, "ENS", True, "up", "10.2", 1, 900, 240, "Vertical displacement of right ear"),
    (67, "pull_l_ear", 10, "ENS", True, "left", "10.3", 1, 900, 300, "Horizontal displacement of left ear"),
    (68, "pull_r_ear", 10, "ENS", True, "right", "10.4", 1, 900, 300, "Horizontal displacement of right ear"),
)

# Mask groups (reference codec mask_index boundaries); names after Greta's Face.java.
GROUPS: Mapping[int, str] = {
    1: "viseme and expression", 2: "jaw, inner lip, chin", 3: "eyelids, eyeballs, pupils",
    4: "eyebrows", 5: "cheeks", 6: "tongue", 7: "head rotation", 8: "outer lip",
    9: "nose", 10: "ears",
}

# Positive direction words -> unit vectors (+x face's left, +y up, +z forward).
# For the AU (rotation) FAPs the vector is the direction the point moves, after
# Xface's DeformableGeometry.cpp; "growing" (pupil dilation) and "concave upward"
# (tongue roll) are not translations and have no vector.
DIRECTION_VECTORS: Mapping[str, tuple[float, float, float] | None] = {
    "left": (1.0, 0.0, 0.0), "right": (-1.0, 0.0, 0.0), "up": (0.0, 1.0, 0.0),
    "down": (0.0, -1.0, 0.0), "forward": (0.0, 0.0, 1.0), "growing": None,
    "concave upward": None, "na": None,
}

# Aliases found in other implementations (mpeg4.md §1.3): BIFS node field names and
# visage spellings, lower-cased. BIFS calls FAPs 53/54 "stretch_l_cornerlip" /
# "stretch_r_cornerlip", which every other source uses for FAPs 6/7 without "_o";
# the canonical names win, so that BIFS spelling is not an alias here.
_ALIASES = {
    "stretch_l_corner": 6, "stretch_r_corner": 7, "lower_b_lip_lm": 10, "lower_b_lip_rm": 11,
    "thrust_r_eyebal": 28, "fap1_viseme": 1, "fap2_expression": 2,
}


@dataclass(frozen=True, slots=True)
class FAP:
    """One row of the FAP table."""

    number: int
    name: str
    group: int
    unit: str  # "MNS", "MW", "ENS", "ES", "IRISD", "AU" or "na" (FAP 1-2)
    bidirectional: bool | None  # None for FAP 1-2
    direction: str  # positive direction word, e.g. "down", "left"
    fp: str | None  # feature point it moves, e.g. "2.1"
    qp: int  # quantiser step
    i_range: int | None  # informative default I-frame range (quantised units), ±
    p_range: int | None
    description: str

    @property
    def index(self) -> int:
        """0-based slot in a 68-value FAP vector (``number - 1``)."""
        return self.number - 1

    @property
    def vector(self) -> tuple[float, float, float] | None:
        """Unit vector of the positive direction, or None (FAP 1-2, pupils, tongue roll)."""
        return DIRECTION_VECTORS[self.direction]

    @property
    def is_rotation(self) -> bool:
        return self.unit == "AU"

    @property
    def range_fapu(self) -> int | None:
        """Informative I-frame range in FAP units (quantised range × QP)."""
        return None if self.i_range is None else self.i_range * self.qp


FAPS: tuple[FAP, ...] = tuple(FAP(*row) for row in _FAP_ROWS)
_BY_NAME = {f.name: f for f in FAPS}
_BY_NAME.update({alias: FAPS[n - 1] for alias, n in _ALIASES.items()})


def fap(key: int | str) -> FAP:
    """Look a FAP up by number (1-68) or name (case-insensitive; known aliases accepted).

    >>> fap(3).name, fap("Open_jaw").number
    ('open_jaw', 3)
    """
    if isinstance(key, bool):
        raise TypeError(f"FAP key must be int or str, not {key!r}")
    if isinstance(key, int):
        if 1 <= key <= N_FAPS:
            return FAPS[key - 1]
        raise KeyError(f"FAP number {key} is outside 1..{N_FAPS}")
    name = key.strip().lower().replace(" ", "")
    try:
        return _BY_NAME[name]
    except KeyError:
        raise KeyError(f"unknown FAP name {key!r}") from None


class FapRangeWarning(UserWarning):
    """A FAP value lies outside its informative quantiser range (not an error)."""


def check_range(number: int, value: float, *, where: str = "") -> None:
    """Warn (``FapRangeWarning``) when *value* exceeds FAP *number*'s informative range."""
    f = FAPS[number - 1]
    limit = f.range_fapu
    if limit is not None and abs(value) > limit:
        prefix = f"{where}: " if where else ""
        warnings.warn(f"{prefix}fap {number} ({f.name}): {value} exceeds the informative "
                      f"range ±{limit}", FapRangeWarning, stacklevel=2)


# ---------------------------------------------------------------- feature points

# (id, description, source of the description: "mpeg4" = mpeg4.md §3,
#  "candide3" = the CANDIDE-3 report's wording, None = no description found)
_FP_ROWS = (
    ("2.1", "jaw / tip of the chin", 'mpeg4'),
    ("2.2", "middle of inner upper lip; MNS0 reference", 'mpeg4'),
    ("2.3", "middle of inner lower lip", 'mpeg4'),
    ("2.4", "left corner of inner lip", 'mpeg4'),
    ("2.5", "right corner of inner lip", 'mpeg4'),
    ("2.6", "left of inner upper lip", 'mpeg4'),
    ("2.7", "right of inner upper lip", 'mpeg4'),
    ("2.8", "left of inner lower lip", 'mpeg4'),
    ("2.9", "right of inner lower lip", 'mpeg4'),
    ("2.10", "chin", 'mpeg4'),
    ("2.11", "Chin left corner", 'candide3'),
    ("2.12", "Chin right corner", 'candide3'),
    ("2.13", "Left corner of jaw bone", 'candide3'),
    ("2.14", "Right corner of jaw bone", 'candide3'),
    ("3.1", "left upper eyelid; IRISD0 reference", 'mpeg4'),
    ("3.2", "right upper eyelid", 'mpeg4'),
    ("3.3", "left lower eyelid", 'mpeg4'),
    ("3.4", "right lower eyelid", 'mpeg4'),
    ("3.5", "left eye; pupil centre 3.5 used for ES0/ENS0", 'mpeg4'),
    ("3.6", "right eye", 'mpeg4'),
    ("3.7", "Outer corner of left eye", 'candide3'),
    ("3.8", "Inner corner of right eye", 'candide3'),
    ("3.9", "Center of lower outer left eyelid", 'candide3'),
    ("3.10", "Center of lower outer right eyelid", 'candide3'),
    ("3.11", "Inner corner of left eye", 'candide3'),
    ("3.12", "Outer corner of right eye", 'candide3'),
    ("3.13", "Center of upper outer left eyelid", 'candide3'),
    ("3.14", "Center of upper outer right eyelid", 'candide3'),
    ("4.1", "inner of left eyebrow", 'mpeg4'),
    ("4.2", "inner of right eyebrow", 'mpeg4'),
    ("4.3", "middle of left eyebrow", 'mpeg4'),
    ("4.4", "middle of right eyebrow", 'mpeg4'),
    ("4.5", "outer of left eyebrow", 'mpeg4'),
    ("4.6", "outer of right eyebrow", 'mpeg4'),
    ("5.1", "left cheek", 'mpeg4'),
    ("5.2", "right cheek", 'mpeg4'),
    ("5.3", "left cheekbone", 'mpeg4'),
    ("5.4", "right cheekbone", 'mpeg4'),
    ("6.1", "tongue tip", 'mpeg4'),
    ("6.2", "tongue center", 'mpeg4'),
    ("6.3", "sides of the tongue", 'mpeg4'),
    ("6.4", "sides of the tongue", 'mpeg4'),
    ("7.1", "skull base / top of spine", 'mpeg4'),
    ("8.1", "middle of outer upper lip", 'mpeg4'),
    ("8.2", "middle of outer lower lip", 'mpeg4'),
    ("8.3", "left corner of outer lip; MW0 reference", 'mpeg4'),
    ("8.4", "right corner of outer lip", 'mpeg4'),
    ("8.5", "left of outer upper lip", 'mpeg4'),
    ("8.6", "right of outer upper lip", 'mpeg4'),
    ("8.7", "left of outer lower lip", 'mpeg4'),
    ("8.8", "right of outer lower lip", 'mpeg4'),
    ("8.9", "Uppermost point of right outer lip contour", 'candide3'),
    ("8.10", "Uppermost point of left outer lip contour", 'candide3'),
    ("9.1", "nostril left", 'mpeg4'),
    ("9.2", "nostril right", 'mpeg4'),
    ("9.3", "nose tip", 'mpeg4'),
    ("9.4", "Bottom right edge of nose", 'candide3'),
    ("9.5", "Bottom left edge of nose", 'candide3'),
    ("9.6", "Right upper edge of nose bone", 'candide3'),
    ("9.7", "Left upper edge of nose bone", 'candide3'),
    ("9.8", "", None),
    ("9.9", "", None),
    ("9.10", "", None),
    ("9.11", "", None),
    ("9.12", "Middle lower edge of nose bone (or nose bump)", 'candide3'),
    ("9.13", "Left lower edge of nose bone", 'candide3'),
    ("9.14", "Right lower edge of nose bone", 'candide3'),
    ("9.15", "bottom middle of the nose; ENS0/MNS0 reference", 'mpeg4'),
    ("10.1", "upper left ear", 'mpeg4'),
    ("10.2", "upper right ear", 'mpeg4'),
    ("10.3", "left ear, pulled by FAP 67 (no description found)", None),
    ("10.4", "right ear, pulled by FAP 68 (no description found)", None),
    ("10.5", "", None),
    ("10.6", "", None),
    ("10.7", "Lower contact point between right ear and face", 'candide3'),
    ("10.8", "Inner contact point between left ear and face", 'candide3'),
    ("10.9", "Upper contact point between left ear and face", 'candide3'),
    ("10.10", "Upper contact point between right ear and face", 'candide3'),
    ("11.1", "Border between hair and forehead", 'candide3'),
    ("11.2", "Right border between hair and forehead", 'candide3'),
    ("11.3", "Left border between hair and forehead", 'candide3'),
    ("11.4", "Top of skull", 'candide3'),
    ("11.5", "", None),
    ("11.6", "", None),
)

# MPEG-4 groups 2..11 hold 14+14+6+4+4+1+10+15+10+6 = 84 points (mpeg4.md §3).


@dataclass(frozen=True, slots=True)
class FeaturePoint:
    id: str  # "group.index", e.g. "8.3"
    description: str
    source: str | None

    @property
    def group(self) -> int:
        return int(self.id.split(".")[0])

    @property
    def faps(self) -> tuple[int, ...]:
        """Numbers of the FAPs that move this point (derived from the FAP table)."""
        return _FAPS_BY_FP.get(self.id, ())


FEATURE_POINTS: Mapping[str, FeaturePoint] = {r[0]: FeaturePoint(*r) for r in _FP_ROWS}
_FAPS_BY_FP: dict[str, tuple[int, ...]] = {}
for _f in FAPS:
    if _f.fp is not None:
        _FAPS_BY_FP[_f.fp] = _FAPS_BY_FP.get(_f.fp, ()) + (_f.number,)
_FAPS_BY_FP["6.4"] = _FAPS_BY_FP.get("6.4", ()) + (47,)  # tongue_roll moves both sides


def feature_point(fp_id: str) -> FeaturePoint:
    """Look a feature point up by its id, e.g. ``"2.1"``."""
    try:
        return FEATURE_POINTS[fp_id]
    except KeyError:
        raise KeyError(f"unknown MPEG-4 feature point {fp_id!r} (groups 2-11)") from None


# ---------------------------------------------------------------- visemes, expressions

# FAP 1 viseme_select values (visage FBAPs.h); phonemes in the standard's examples.
VISEMES: tuple[tuple[int, str, str, str], ...] = (
    (0, "sil", "none (neutral face)", ""),
    (1, "PP", "p, b, m", "put, bed, mill"),
    (2, "FF", "f, v", "far, voice"),
    (3, "TH", "T, D", "think, that"),
    (4, "DD", "t, d", "tip, doll"),
    (5, "kk", "k, g", "call, gas"),
    (6, "CH", "tS, dZ, S", "chair, join, she"),
    (7, "SS", "s, z", "sir, zeal"),
    (8, "nn", "n, l", "lot, not"),
    (9, "RR", "r", "red"),
    (10, "aa", "A:", "car"),
    (11, "E", "e", "bed"),
    (12, "ih", "I", "tip"),
    (13, "oh", "O", "top"),
    (14, "ou", "U", "book"),
)

# FAP 2 expression_select values (visage ExpressionNameString).
EXPRESSIONS: tuple[tuple[int, str, str], ...] = (
    (0, "neutral", "Neutral face, no expression"),
    (1, "joy", "The eyebrows are relaxed. The mouth is open and the mouth corners pulled back "
               "toward the ears."),
    (2, "sadness", "The inner eyebrows are bent upward. The eyes are slightly closed. The mouth "
                   "is relaxed."),
    (3, "anger", "The inner eyebrows are pulled downward and together. The eyes are wide open. "
                 "The lips are pressed against each other or opened to expose the teeth."),
    (4, "fear", "The eyebrows are raised and pulled together. The inner eyebrows are bent "
                "upward. The eyes are tense and alert."),
    (5, "disgust", "The eyebrows and eyelids are relaxed. The upper lip is raised and curled, "
                   "often asymmetrically."),
    (6, "surprise", "The eyebrows are raised. The upper eyelids are wide open, the lower "
                    "relaxed. The jaw is opened."),
)

# ---------------------------------------------------------------- FAPU

# unit -> (point a, point b, axis): X0 = a[axis] - b[axis]; the unit is X0 / 1024.
FAPU_RULES: Mapping[str, tuple[str, str, int]] = {
    "MW": ("8.3", "8.4", 0),     # mouth width
    "MNS": ("9.15", "2.2", 1),   # mouth-nose separation
    "ENS": ("3.5", "9.15", 1),   # eye-nose separation
    "ES": ("3.5", "3.6", 0),     # eye separation
    "IRISD": ("3.1", "3.3", 1),  # iris diameter = upper minus lower eyelid in the neutral face
}
FAPU_NAMES = tuple(FAPU_RULES) + ("AU",)


def compute_fapu(points: Mapping[str, "tuple[float, float, float] | list[float]"]) -> dict[str, float]:
    """FAPU (model units per FAP unit) from a neutral face's feature points.

    Parameters
    ----------
    points : mapping of FP id -> (x, y, z) in model units, head-centred axes.

    Returns
    -------
    dict with MW, MNS, ENS, ES, IRISD (each X0/1024, model units) and AU (1e-5, radians).

    Raises
    ------
    KeyError naming the missing feature point; ValueError when a distance is not positive.
    """
    out: dict[str, float] = {}
    for unit, (a, b, axis) in FAPU_RULES.items():
        for p in (a, b):
            if p not in points:
                raise KeyError(f"FAPU {unit} needs feature point {p}, which the face does not define")
        x0 = float(points[a][axis]) - float(points[b][axis])
        if not math.isfinite(x0) or x0 <= 0:
            raise ValueError(f"FAPU {unit}0 = {a}{'xyz'[axis]} - {b}{'xyz'[axis]} = {x0}: "
                             "must be positive in the neutral face")
        out[unit] = x0 / 1024.0
    out["AU"] = AU_RAD
    return out
