"""Xface ``.fdp`` face-definition files (XfaceEd XML), read-only (private; see the package).

What fapstream takes from one (``shared/reference/mpeg4.md`` §3, the
conformance file ``xface_alice.fdp``)::

    <head><fapu ENS0="51" ES0="69" IRISD0="16" MNS0="30" MW0="50"/> ...</head>
    <fdp affects="alice.wrl_3" index="2395" name="2.1">
      <indices>0 1 2 …</indices>
      <influence fap="2" type="RaisedCosInfluenceSph" weight="0.3"/>
    </fdp>

The FAPU attributes are the neutral-face distances X0 in model units; the
unit is X0/1024 (AU is 1e-5 rad whatever the face). Xface numbers FAPs from 0
in ``influence fap=``: ``fap="2"`` is FAP 3 (open_jaw). The mesh files the
entities name are VRML and are not read here.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any
from xml.parsers import expat

from fapstream.errors import FileFormatError
from fapstream.fap import AU_RAD, FAPU_RULES, N_FAPS

from . import _text
from ._text import Source

__all__ = ["FdpInfluence", "FdpPoint", "FdpFile", "read_fdp"]

# Xface writes FAP numbers 0-based in <influence fap=...> (FP 2.1 carries fap="2",
# which only makes sense as FAP 3 open_jaw, whose feature point is 2.1).
_XFACE_FAP_BASE = 0


@dataclass(frozen=True)
class FdpInfluence:
    """How a FAP moves the vertices of a feature point's zone."""

    fap: int  # FAP number, 1..68 (converted from Xface's 0-based attribute)
    type: str  # Xface influence function, e.g. "RaisedCosInfluenceSph"
    weight: float


@dataclass(frozen=True)
class FdpPoint:
    """One ``<fdp>`` entry: a feature point on one mesh and the vertices it moves.

    A feature point may appear once per mesh (3.1 on the skin and on an eyeball).
    """

    name: str  # MPEG-4 feature point id, e.g. "2.1"
    affects: str  # mesh (Xface submesh alias), e.g. "alice.wrl_3"
    index: int | None  # the feature point's own vertex
    indices: tuple[int, ...]  # vertices of its zone
    influences: tuple[FdpInfluence, ...]
    line: int  # where it is in the file


@dataclass(frozen=True)
class FdpFile:
    """What fapstream reads from an ``.fdp`` file.

    Attributes
    ----------
    version : the ``<file version=…>`` string, or None.
    fapu0 : {"MW0": …, "MNS0": …, "ENS0": …, "ES0": …, "IRISD0": …} as written (model units).
    fapu : {"MW": X0/1024, …, "AU": 1e-5}: model units (radians for AU) per FAP unit,
        the same keys as ``fapstream.fap.compute_fapu``.
    translation : (x, y, z) of ``<translation>``, or None.
    rotation : (angle, axis_x, axis_y, axis_z) of ``<rotation>``, or None.
    points : the ``<fdp>`` entries in file order.
    """

    version: str | None
    fapu0: dict[str, float]
    fapu: dict[str, float]
    translation: tuple[float, float, float] | None
    rotation: tuple[float, float, float, float] | None
    points: tuple[FdpPoint, ...] = field(default_factory=tuple)

    def point(self, name: str, affects: str | None = None) -> FdpPoint:
        """The entry for feature point *name* (on mesh *affects* when given)."""
        for p in self.points:
            if p.name == name and (affects is None or p.affects == affects):
                return p
        raise KeyError(f"no <fdp name={name!r}" + (f" affects={affects!r}" if affects else "") + ">")


def read_fdp(source: Source) -> FdpFile:
    """Read an Xface ``.fdp`` file.

    Parameters
    ----------
    source : a path or an open stream.

    Raises
    ------
    FileFormatError naming the file, the line and the element/attribute
    (malformed XML, no ``<fapu>``, a non-numeric or non-positive FAPU, a bad
    vertex index, an influence FAP outside 1..68).
    """
    data, path = _text.load(source)
    return _Reader(path).parse(data)


class _Reader:
    def __init__(self, path: str) -> None:
        self.path = path
        self.parser = expat.ParserCreate()
        self.parser.StartElementHandler = self.start
        self.parser.EndElementHandler = self.end
        self.parser.CharacterDataHandler = self.text
        self.version: str | None = None
        self.fapu0: dict[str, float] | None = None
        self.translation = None
        self.rotation = None
        self.points: list[FdpPoint] = []
        self.current: dict[str, Any] | None = None
        self.in_indices = False
        self.root_seen = False

    def err(self, msg: str, line: int | None = None) -> FileFormatError:
        return FileFormatError(msg, path=self.path, line=line or self.parser.CurrentLineNumber)

    def number(self, element: str, attrs: dict, key: str) -> float:
        if key not in attrs:
            raise self.err(f"<{element}> lacks the attribute {key}")
        try:
            value = float(attrs[key])
        except ValueError:
            raise self.err(f"<{element} {key}={attrs[key][:40]!r}>: not a number") from None
        if not math.isfinite(value):
            raise self.err(f"<{element} {key}={attrs[key][:40]!r}>: not finite")
        return value

    def integer(self, element: str, text: str, what: str) -> int:
        t = text.strip()
        if not (t.isascii() and t.isdigit()) or len(t) > 12:
            raise self.err(f"<{element}> {what}: {t[:40]!r} is not a non-negative integer")
        return int(t)

    def parse(self, data: bytes) -> FdpFile:
        try:
            self.parser.Parse(data, True)
        except expat.ExpatError as e:
            raise FileFormatError(f"not well-formed XML: {expat.ErrorString(e.code)} "
                                  f"(column {e.offset})", path=self.path, line=e.lineno) from e
        except LookupError as e:  # <?xml encoding="..."?> names a codec Python lacks
            raise FileFormatError(f"XML declares an unknown encoding: {e}", path=self.path,
                                  line=1) from e
        if not self.root_seen:
            raise FileFormatError("not an .fdp file: the root element is not <xfdp>", path=self.path)
        if self.fapu0 is None:
            raise FileFormatError("no <fapu> element (FAPU attributes MW0, MNS0, ENS0, ES0, IRISD0)",
                                  path=self.path)
        fapu = {unit: self.fapu0[unit + "0"] / 1024.0 for unit in FAPU_RULES}
        fapu["AU"] = AU_RAD
        return FdpFile(self.version, dict(self.fapu0), fapu, self.translation, self.rotation,
                       tuple(self.points))

    def start(self, name: str, attrs: dict) -> None:
        line = self.parser.CurrentLineNumber
        if not self.root_seen:
            if name != "xfdp":
                raise self.err(f"not an .fdp file: the root element is <{name[:40]}>, not <xfdp>")
            self.root_seen = True
        if name == "file":
            self.version = attrs.get("version")
        elif name == "fapu":
            fapu0 = {}
            for unit in FAPU_RULES:
                x0 = self.number("fapu", attrs, unit + "0")
                if x0 <= 0:
                    raise self.err(f"<fapu {unit}0={attrs[unit + '0'][:40]!r}>: must be positive")
                fapu0[unit + "0"] = x0
            self.fapu0 = fapu0
        elif name == "translation":
            self.translation = tuple(self.number(name, attrs, k) for k in ("x", "y", "z"))
        elif name == "rotation":
            self.rotation = tuple(self.number(name, attrs, k)
                                  for k in ("axis_angle", "axis_x", "axis_y", "axis_z"))
        elif name == "fdp":
            if "name" not in attrs:
                raise self.err("<fdp> lacks the attribute name")
            index = attrs.get("index")
            self.current = {"name": attrs["name"], "affects": attrs.get("affects", ""),
                            "index": None if index is None else self.integer("fdp", index, "index"),
                            "indices": [], "influences": [], "line": line}
        elif name == "indices":
            if self.current is None:
                raise self.err("<indices> outside an <fdp>")
            self.in_indices = True
            self.current["text"] = []
        elif name == "influence":
            if self.current is None:
                raise self.err("<influence> outside an <fdp>")
            raw = attrs.get("fap")
            if raw is None:
                raise self.err("<influence> lacks the attribute fap")
            number = self.integer("influence", raw, "fap") + 1 - _XFACE_FAP_BASE
            if not 1 <= number <= N_FAPS:
                raise self.err(f"<influence fap={raw[:40]!r}>: FAP {number} is outside 1..{N_FAPS} "
                               "(the attribute is 0-based)")
            self.current["influences"].append(
                FdpInfluence(number, attrs.get("type", ""), self.number("influence", attrs, "weight")))

    def text(self, data: str) -> None:
        if self.in_indices and self.current is not None:
            self.current["text"].append(data)

    def end(self, name: str) -> None:
        if name == "indices" and self.current is not None:
            self.in_indices = False
            words = "".join(self.current.pop("text", [])).split()
            self.current["indices"] += [self.integer("indices", w, "vertex index") for w in words]
        elif name == "fdp" and self.current is not None:
            c = self.current
            self.points.append(FdpPoint(c["name"], c["affects"], c["index"], tuple(c["indices"]),
                                        tuple(c["influences"]), c["line"]))
            self.current = None
