"""The project's own MPEG-4 face: spline-deformation rig and pyrender renderer.

``load_face(path=None) -> Face`` (None = the default face shipped in
``data/default_face``), ``Rig(face, scheme="extended", cache_dir=None)`` with
``rig.deform(fap_values) -> {mesh: vertices}``, and the consumer
``RigRenderer`` (registered as ``"spline_rig"``) that renders frames with
pyrender to PNG sequences or MP4 with the stream's audio.

Modules: ``face`` (folder format, validation), ``default_face`` (the
procedural head), ``splines``, ``bind`` (imprints, zones, sparse ``W``),
``deform`` (``Rig``), ``candide`` (the CANDIDE-3 face and its own units),
``render`` (``RigRenderer``, views). pyrender is imported only by ``render``.
See docs/faces.md.
"""
from __future__ import annotations

from typing import Any

from .deform import Rig, rotation
from .face import Curve, Face, load_face

__all__ = ["load_face", "Face", "Curve", "Rig", "rotation", "RigRenderer", "load_candide"]


def __getattr__(name: str) -> Any:
    if name == "RigRenderer":
        from .render import RigRenderer
        return RigRenderer
    if name == "load_candide":
        from .candide import load_candide
        return load_candide
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
