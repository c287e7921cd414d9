"""SiGML reader: the non-manual part of ``<hamgestural_sign>`` and ``<hns_sign>`` signs.

::

    >>> signs = read_sigml('<sigml><hamgestural_sign gloss="mug"><sign_nonmanual>'
    ...   '<mouthing_tier><mouth_picture picture="mVg"/></mouthing_tier>'
    ...   '</sign_nonmanual></hamgestural_sign></sigml>')
    >>> signs[0].gloss, signs[0].tiers[0].items[0]
    ('mug', Action(element='mouth_picture', value='mVg', amount=1.0, speed=1.0, line=1, column=80))

Gestural SiGML (``<sign_nonmanual>`` with ``mouthing_tier``, ``facialexpr_tier``,
``head_tier``, ``eyegaze_tier`` and their ``*_par`` groups) and HamNoSys SiGML
(``<hamnosys_nonmanual>`` with ``hnm_*`` elements, grouped into the same tiers as
UEA's h2s stylesheet does) both become ``Sign`` objects: a gloss and a list of
tiers, each a sequence of steps, a step one action or a parallel group. The
manual part is not read (a face realizer has no hands); a sign without
non-manuals is a valid, neutral sign.

Safety: the XML is parsed with expat with DTDs refused, so no entity expansion
("billion laughs") and no external entity can be triggered. Errors name
``line:column``, the element and the attribute.

Next: ``fapstream.signing.realize`` (signs + timing -> frames), ``docs/signing.md``.
"""
from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path
from xml.parsers import expat

from ..errors import FileFormatError

__all__ = ["Action", "Tier", "Sign", "read_sigml", "load_sigml", "MAX_SIGML_BYTES"]

MAX_SIGML_BYTES = 16 * 1024 * 1024   # a SiGML document is text; 16 MiB is thousands of signs

# tier element -> its parallel-group element, as in the SiGML DTD
_TIERS = {"mouthing_tier": "mouthing_par", "facialexpr_tier": "facial_expr_par", "head_tier": "head_par",
          "eyegaze_tier": "eye_par", "shoulder_tier": "shoulder_par", "body_tier": "body_par",
          "extra_tier": "extra_par"}
# action element -> the attribute holding its code or picture (eye_gaze: "direction"
# in the DTD; some authoring tools write "movement": both are read)
_ACTIONS = {"mouth_picture": ("picture",), "mouth_gesture": ("movement",), "mouth_meta": ("mouthmetatype",),
            "eye_brows": ("movement",), "eye_lids": ("movement",), "nose": ("movement",),
            "head_movement": ("movement",), "eye_gaze": ("direction", "movement"),
            "shoulder_movement": ("movement",), "body_movement": ("movement",), "extra_movement": ("movement",),
            "neutral": ()}
# HamNoSys SiGML: hnm_* element -> (tier, gestural action element, attribute)
_HNM = {"hnm_mouthpicture": ("mouthing_tier", "mouth_picture", "picture"),
        "hnm_mouthgesture": ("mouthing_tier", "mouth_gesture", "tag"),
        "hnm_eyebrows": ("facialexpr_tier", "eye_brows", "tag"),
        "hnm_eyelids": ("facialexpr_tier", "eye_lids", "tag"),
        "hnm_nose": ("facialexpr_tier", "nose", "tag"),
        "hnm_head": ("head_tier", "head_movement", "tag"),
        "hnm_eyegaze": ("eyegaze_tier", "eye_gaze", "tag"),
        "hnm_shoulder": ("shoulder_tier", "shoulder_movement", "tag"),
        "hnm_body": ("body_tier", "body_movement", "tag"),
        "hnm_extra": ("extra_tier", "extra_movement", "tag")}
_SIGNS = ("hamgestural_sign", "hns_sign")


@dataclass(frozen=True)
class Action:
    """One non-manual action: ``element`` (``eye_brows``...), its code or SAMPA picture."""

    element: str
    value: str
    amount: float = 1.0
    speed: float = 1.0
    line: int = 0
    column: int = 0


@dataclass(frozen=True)
class Tier:
    """A tier's steps in order; a step is a tuple of actions that run in parallel."""

    name: str
    steps: tuple[tuple[Action, ...], ...]

    @property
    def items(self) -> list[Action]:
        return [a for step in self.steps for a in step]


@dataclass(frozen=True)
class Sign:
    gloss: str
    tiers: tuple[Tier, ...] = ()
    line: int = 0
    duration_s: float | None = None  # JASigning's optional ``duration`` attribute (seconds)

    @property
    def manual_only(self) -> bool:
        return not any(t.steps for t in self.tiers)


@dataclass
class _El:
    name: str
    attrs: dict[str, str]
    line: int
    column: int
    children: list[_El] = field(default_factory=list)


class _Refused(Exception):
    pass


def _parse_xml(data: bytes | str, where: str) -> _El:
    p = expat.ParserCreate()
    root: list[_El] = []
    stack: list[_El] = []

    def start(name: str, attrs: dict[str, str]) -> None:
        el = _El(name, attrs, p.CurrentLineNumber, p.CurrentColumnNumber + 1)
        (stack[-1].children if stack else root).append(el)
        stack.append(el)

    def end(name: str) -> None:
        stack.pop()

    def doctype(*_a) -> None:
        raise _Refused("a DOCTYPE (DTDs, entities and external references are refused)")

    def entity(*_a) -> None:
        raise _Refused("an entity declaration (entity expansion is refused)")

    p.StartElementHandler = start
    p.EndElementHandler = end
    p.StartDoctypeDeclHandler = doctype
    p.EntityDeclHandler = entity
    p.ExternalEntityRefHandler = lambda *a: 0  # never fetch: returning 0 makes expat fail
    p.SetParamEntityParsing(expat.XML_PARAM_ENTITY_PARSING_NEVER)
    try:
        p.Parse(data, True)
    except _Refused as e:
        raise FileFormatError(f"{p.CurrentLineNumber}:{p.CurrentColumnNumber + 1}: {e}", path=where) from None
    except expat.ExpatError as e:
        raise FileFormatError(f"{e.lineno}:{e.offset + 1}: malformed XML: {expat.ErrorString(e.code)}",
                              path=where) from None
    except LookupError as e:   # the XML declaration names an encoding Python does not have
        raise FileFormatError(f"1:1: malformed XML: the declaration's {e}", path=where) from None
    if not root:
        raise FileFormatError("1:1: empty document", path=where)
    return root[0]


def _number(el: _El, attr: str, where: str, default: float, lo: float, hi: float) -> float:
    raw = el.attrs.get(attr)
    if raw is None:
        return default
    try:
        v = float(raw)
    except ValueError:
        v = float("nan")
    if not lo <= v <= hi:  # NaN fails too
        raise FileFormatError(f"{el.line}:{el.column}: <{el.name}> {attr}={raw!r}: expected a number in "
                              f"[{lo:g}, {hi:g}]", path=where)
    return v


def _action(el: _El, where: str, name: str | None = None, attr: str | None = None) -> Action:
    """An action; an element we do not know (``avatar_morph``...) keeps its name for a warning."""
    name = name or el.name
    attrs = (attr,) if attr else _ACTIONS.get(name, ())
    value = next((el.attrs[a] for a in attrs if a in el.attrs), None)
    if value is None and attrs:
        raise FileFormatError(f"{el.line}:{el.column}: <{el.name}> needs attribute {attrs[0]!r}", path=where)
    return Action(name, (value or "").strip(), _number(el, "amount", where, 1.0, 0.0, 4.0),
                  _number(el, "speed", where, 1.0, 0.05, 20.0), el.line, el.column)


def _tier(el: _El, where: str) -> Tier:
    par = _TIERS[el.name]
    # Elements we do not know (vendor extensions such as JASigning's <avatar_morph>)
    # are kept as actions of their own name: the realizer warns about them and plays
    # the rest, as the issue asks for unknown codes.
    steps: list[tuple[Action, ...]] = []
    for ch in el.children:
        if ch.name == par or ch.name.endswith("_par"):
            group = tuple(_action(a, where) for a in ch.children)
            if group:
                steps.append(group)
        else:
            steps.append((_action(ch, where),))
    return Tier(el.name, tuple(steps))


def _gestural_nonmanual(el: _El, where: str) -> list[Tier]:
    tiers = []
    for ch in el.children:
        if ch.name in _TIERS:
            tiers.append(_tier(ch, where))
        # anything else inside sign_nonmanual (vendor extras) is not face data: skipped
    return tiers


def _hns_nonmanual(el: _El, where: str) -> list[Tier]:
    grouped: dict[str, list[Action]] = {}
    for ch in el.children:
        if ch.name in _HNM:
            tier, name, attr = _HNM[ch.name]
            grouped.setdefault(tier, []).append(_action(ch, where, name, attr))
    # h2s groups several hnm_* of one tier into one parallel step (UEA's stylesheet)
    return [Tier(t, (tuple(acts),)) for t, acts in grouped.items()]


def _sign(el: _El, where: str) -> Sign:
    gloss = el.attrs.get("gloss", "").strip() or f"sign@{el.line}"
    tiers: list[Tier] = []
    for ch in el.children:
        if ch.name == "sign_nonmanual":
            tiers += _gestural_nonmanual(ch, where)
        elif ch.name == "hamnosys_nonmanual":
            tiers += _hns_nonmanual(ch, where)
    duration = _number(el, "duration", where, 0.0, 0.0, 60.0) if "duration" in el.attrs else None
    return Sign(gloss, tuple(tiers), el.line, duration or None)


def read_sigml(data: bytes | str, *, path: str | os.PathLike | None = None) -> list[Sign]:
    """The signs of a SiGML document (text or bytes), in order."""
    where = str(path) if path is not None else "<sigml>"
    if len(data) > MAX_SIGML_BYTES:
        raise FileFormatError(f"larger than {MAX_SIGML_BYTES // 2**20} MiB", path=where)
    root = _parse_xml(data, where)
    if root.name in _SIGNS:
        return [_sign(root, where)]
    if root.name != "sigml":
        raise FileFormatError(f"{root.line}:{root.column}: root element is <{root.name}>, expected <sigml>",
                              path=where)
    return [_sign(ch, where) for ch in root.children if ch.name in _SIGNS]


def load_sigml(path: str | os.PathLike) -> list[Sign]:
    """``read_sigml`` of a file (a regular file of at most ``MAX_SIGML_BYTES``)."""
    p = Path(path)
    try:
        if not p.is_file():
            raise FileFormatError("not a regular file" if p.exists() else "No such file or directory", path=str(p))
        if p.stat().st_size > MAX_SIGML_BYTES:
            raise FileFormatError(f"larger than {MAX_SIGML_BYTES // 2**20} MiB", path=str(p))
        data = p.read_bytes()
    except OSError as e:
        raise FileFormatError(e.strerror or str(e), path=str(p)) from e
    return read_sigml(data, path=p)
