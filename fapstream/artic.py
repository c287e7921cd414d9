"""Names of the articulatory parameters (DESIGN §4).

All parameters are 0 in the neutral face (mouth closed, lips touching, teeth
together, tongue at rest). ``lip_open`` is the *total* inner-lip aperture with
the jaw included: 0 means touching lips at any jaw opening, < 0 pressed.

The coarticulation engine (``fapstream.coart``) produces tracks of these; the
FAP mapping turns them into frames; the tongue block is also sent on the wire
as its own named list (``hello.tongue_names``).
"""
from __future__ import annotations

__all__ = ["LIP_PARAMS", "TONGUE_PARAMS", "ARTIC_PARAMS", "PARAM_RANGES"]

# name -> (min, max) in normalised units
PARAM_RANGES: dict[str, tuple[float, float]] = {
    "jaw": (0.0, 1.0),             # jaw opening (rotation share)
    "lip_open": (-0.2, 1.0),       # total inner-lip aperture; < 0 = pressed
    "lip_width": (-1.0, 1.0),      # spread (+) vs rounded (-)
    "protrusion": (0.0, 1.0),
    "upper_lip": (0.0, 1.0),       # upper-lip raise (shows upper teeth)
    "lower_lip_tuck": (0.0, 1.0),  # lower lip to upper teeth (f, v)
    # tongue, after Engwall's parameters
    "tongue_tip_height": (-1.0, 1.0),
    "tongue_tip_advance": (-1.0, 1.0),
    "tongue_body_height": (-1.0, 1.0),
    "tongue_body_advance": (-1.0, 1.0),
    "tongue_groove": (-1.0, 1.0),
    "tongue_width": (-1.0, 1.0),
}
ARTIC_PARAMS: tuple[str, ...] = tuple(PARAM_RANGES)
TONGUE_PARAMS: tuple[str, ...] = tuple(p for p in ARTIC_PARAMS if p.startswith("tongue_"))
LIP_PARAMS: tuple[str, ...] = tuple(p for p in ARTIC_PARAMS if not p.startswith("tongue_"))
