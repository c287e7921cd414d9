"""Key-phone poses and the contact sheet (``fapstream face sheet``).

``phone_faps(phone)``: the (68,) FAP values of a Czech phone's articulatory
target (``fapstream.coart.targets``) mapped with the producer's gains, the
pose the coarticulation model aims for at the segment's target point.
``contact_sheet(driver)``: rest, p/b/m, a, e, i, o, u, f/v, l, š from the
front, three-quarter and mouth views, one labelled image.
"""
from __future__ import annotations

import numpy as np

__all__ = ["KEY_PHONES", "phone_faps", "contact_sheet", "driver_for"]

# (label, Czech phone symbol (DESIGN §3), or None for rest): the phones whose mouth
# shapes a viewer checks first: closure, the five vowels, labiodental, tongue tip, postalveolar
KEY_PHONES = (("rest", None), ("p/b/m", "p"), ("a", "a"), ("e", "e"), ("i", "i"), ("o", "o"), ("u", "u"),
              ("f/v", "f"), ("l", "l"), ("š", "S"))
SHEET_VIEWS = ("front", "three-quarter", "mouth")


def phone_faps(phone: str | None, lang: str = "cs") -> np.ndarray:
    """(68,) FAP values of *phone*'s target (None = rest)."""
    if phone is None:
        return np.zeros(68)
    from fapstream.coart.targets import targets
    from fapstream.frames import fap_values
    return np.asarray(fap_values(np.array([targets(lang, phone)]))[0], float)


def driver_for(face: str | None, drive: str = "rig", cache_dir=None):
    """A Rig (``drive="rig"``) or an ArkitFace (``"arkit"``) for a face name/folder."""
    from .deform import Rig
    from .face import load_face
    f = load_face(face)
    if drive == "arkit":
        from .arkit_face import ArkitFace
        return ArkitFace(f, rig=Rig(f, cache_dir=cache_dir))
    if drive != "rig":
        raise ValueError(f"unknown drive {drive!r}; known: rig, arkit")
    return Rig(f, cache_dir=cache_dir)


def contact_sheet(driver, *, cell=(256, 192), views=SHEET_VIEWS, phones=KEY_PHONES, title: str | None = None,
                  progress=None) -> np.ndarray:
    """(H, W, 3) uint8: one row per view, one column per key phone, labelled."""
    from PIL import Image, ImageDraw

    from .render import FaceScene
    w, h = cell
    head = 18
    rows = []
    for view in views:
        scene = FaceScene(driver, size=cell, view=view)
        row = []
        for label, ph in phones:
            if progress:
                progress(f"{view} {label}")
            row.append(scene.render(phone_faps(ph)))
        scene.close()
        rows.append(np.hstack(row))
    body = np.vstack(rows)
    top = 22 if title else 0
    img = Image.new("RGB", (body.shape[1] + 90, body.shape[0] + head + top), (32, 32, 36))
    img.paste(Image.fromarray(body), (90, head + top))
    d = ImageDraw.Draw(img)
    font = _label_font()
    if title:
        d.text((6, 4), title, fill=(235, 235, 235), font=font)
    for k, (label, _) in enumerate(phones):
        d.text((90 + k * w + w // 2 - 4 * len(label), top + 3), label, fill=(235, 235, 235), font=font)
    for r, view in enumerate(views):
        d.text((6, top + head + r * h + h // 2 - 6), view, fill=(235, 235, 235), font=font)
    return np.asarray(img)


def _label_font():
    """DejaVu Sans (shipped with matplotlib): Pillow's default font has no 'š'."""
    from PIL import ImageFont
    try:
        from matplotlib import font_manager
        return ImageFont.truetype(font_manager.findfont("DejaVu Sans", fallback_to_default=True), 11)
    except (ImportError, OSError, ValueError):
        return ImageFont.load_default()
