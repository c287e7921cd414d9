"""A BML 1.0 realizer for the face: ``<bml>`` blocks -> behaviours, a speech request and feedback.

Namespace ``http://www.bml-initiative.org/bml/bml-1.0`` (BML 1.0 standard,
bml-initiative.org). ``parse_bml(xml)`` reads one block; ``realize(block)``
resolves its sync references into times and makes ``Behaviour`` objects
(``fapstream.behaviour.behaviours``) plus a speech request and the BML feedback
(``blockProgress``, ``syncPointProgress``, ``warningFeedback``) of the block.
``docs/behaviour.md`` has the table of every element and lexeme.

Supported: ``<speech>`` (``<text>`` with ``<sync id>`` markers, timed at word
level by the front end; several play one after another), the extension
``<fs:vocalisation name="laugh|ehe|hmm|aha|oh">`` (namespace ``FAPSTREAM_NS``:
a nonverbal sound with its own face, placed like a speech), ``<faceLexeme>`` (all 17 lexemes), ``<faceFacs>``,
``<faceShift>``, ``<head lexeme="NOD|SHAKE" repetition amount>``,
``<headDirectionShift>``, ``<gaze>`` / ``<gazeShift>``, ``<wait>``, ``<required>``
(its children are realized like the others). ``composition`` MERGE / APPEND /
REPLACE is read here and acted on by whoever schedules blocks (the producer).

Targets: a face-only realizer has no scene. ``target`` may be a direction name
(LEFT, RIGHT, UP, DOWN, UPLEFT ...), ``AHEAD``/``CAMERA``/``USER``/``INTERLOCUTOR``
(straight ahead: the camera stands for the interlocutor), or ``"yaw,pitch"`` in
degrees (yaw + to the character's left, pitch + down); ``offsetAngle`` (degrees)
and ``offsetDirection`` turn from there. Any other target (a scene object) is
treated as straight ahead with a warningFeedback naming it.

Sync references: a number (seconds from the block start), ``beh:sync``,
``beh:sync+0.3`` / ``-0.3``, a speech marker ``s1:w2``, and ``blk:start`` /
``blk:end`` for this block. Cycles and references to nothing are refused
(``BmlError``) with the chain named. Unsupported core behaviours (gesture,
pointing, posture, postureShift, locomotion) and unknown lexemes / action units
give a warningFeedback; the block goes on.

XML safety: the document is read with expat directly; a DOCTYPE (and so any
entity declaration, internal or external) is refused before expat expands
anything, so "billion laughs" and external entities cannot happen.
"""
from __future__ import annotations

import math
import re
import xml.parsers.expat
from dataclasses import dataclass, field
from typing import Callable, Mapping

from ..errors import FapStreamError
from ..protocol import MAX_BML_BYTES, MAX_UTTERANCE_NS
from .behaviours import SYNC_NAMES, Behaviour, Oscillation, Pulse, Shift, SyncPoints
from .shapes import AU_FAPS, EXPRESSIONS, FACE_LEXEMES, GAZE_DIRECTIONS, HEAD_LEXEMES, au_shape, deg_to_au

__all__ = ["BML_NS", "FAPSTREAM_NS", "BmlError", "BmlNode", "BmlBlock", "FeedbackItem", "Realization",
           "parse_bml", "block_from_json", "realize", "ELEMENT_SUPPORT", "UNSUPPORTED_CORE", "MAX_BML_BYTES"]

BML_NS = "http://www.bml-initiative.org/bml/bml-1.0"
# fapstream's BML extension (BML 1.0 "Extensions": elements in another namespace):
# <fs:vocalisation id="v1" name="laugh"/> — a nonverbal sound with its face (nonverbal.py)
FAPSTREAM_NS = "https://github.com/fapstream/bml"
MAX_NODES = 10_000
NS_PER_S = 1_000_000_000
MAX_BLOCK_S = MAX_UTTERANCE_NS / NS_PER_S   # a block is as long as a live utterance may be (10 min)


class BmlError(FapStreamError, ValueError):
    """Malformed BML or unresolvable timing; the message is one line (line:column, element, attribute)."""


@dataclass
class BmlNode:
    tag: str                      # local name
    ns: str | None
    attrs: dict[str, str]
    line: int
    col: int
    children: list[BmlNode | str] = field(default_factory=list)
    path: str | None = None       # for blocks made from JSON (behave): "$.behaviours[2]"

    def where(self, attr: str | None = None) -> str:
        a = f" attribute {attr!r}" if attr else ""
        if self.path is not None:
            return f"{self.path}: <{self.tag}>{a}"
        return f"line {self.line}:{self.col}: <{self.tag}>{a}"


@dataclass
class BmlBlock:
    id: str
    composition: str
    character: str | None
    node: BmlNode


def _split(name: str) -> tuple[str | None, str]:
    ns, _, local = name.rpartition(" ")
    return (ns or None), local


def parse_bml(text: str | bytes) -> BmlBlock:
    """Parse one ``<bml>`` block; ``BmlError`` with line:column on anything malformed."""
    data = text.encode("utf-8") if isinstance(text, str) else bytes(text)
    if len(data) > MAX_BML_BYTES:
        raise BmlError(f"BML of {len(data)} bytes exceeds the {MAX_BML_BYTES}-byte limit")
    p = xml.parsers.expat.ParserCreate(namespace_separator=" ")
    p.SetParamEntityParsing(xml.parsers.expat.XML_PARAM_ENTITY_PARSING_NEVER)
    stack: list[BmlNode] = []
    root: list[BmlNode] = []
    count = [0]

    def pos() -> str:
        return f"line {p.CurrentLineNumber}:{p.CurrentColumnNumber + 1}"

    def doctype(name, sysid, pubid, has_internal):
        raise BmlError(f"{pos()}: a DOCTYPE is not allowed in BML (entities are refused)")

    def entity(*args):
        raise BmlError(f"{pos()}: entity declarations are refused")

    def start(name, attrs):
        count[0] += 1
        if count[0] > MAX_NODES:
            raise BmlError(f"{pos()}: more than {MAX_NODES} elements")
        ns, local = _split(name)
        node = BmlNode(local, ns, {_split(k)[1]: v for k, v in attrs.items()},
                       p.CurrentLineNumber, p.CurrentColumnNumber + 1)
        if stack:
            stack[-1].children.append(node)
        else:
            root.append(node)
        stack.append(node)

    def end(name):
        stack.pop()

    def chars(s):
        if stack:
            stack[-1].children.append(s)

    p.StartDoctypeDeclHandler = doctype
    p.EntityDeclHandler = entity
    p.UnparsedEntityDeclHandler = entity
    p.ExternalEntityRefHandler = lambda *a: (_ for _ in ()).throw(
        BmlError(f"{pos()}: external entities are refused"))
    p.StartElementHandler = start
    p.EndElementHandler = end
    p.CharacterDataHandler = chars
    try:
        p.Parse(data, True)
    except xml.parsers.expat.ExpatError as e:
        raise BmlError(f"line {e.lineno}:{e.offset + 1}: malformed XML: "
                       f"{xml.parsers.expat.ErrorString(e.code)}") from None
    except LookupError as e:   # the XML declaration names an encoding Python does not have
        raise BmlError(f"line 1:1: malformed XML: the declaration's {e}") from None
    except RecursionError:
        raise BmlError("BML nests too deep") from None
    node = root[0]
    if node.tag != "bml":
        raise BmlError(f"{node.where()}: the root element must be <bml>, got <{node.tag}>")
    if node.ns != BML_NS:
        raise BmlError(f"{node.where()}: <bml> must be in namespace {BML_NS} (xmlns=...), got "
                       f"{node.ns or 'none'}")
    bid = node.attrs.get("id")
    if not bid:
        raise BmlError(f"{node.where('id')}: a <bml> block needs an id")
    comp = node.attrs.get("composition", "MERGE").upper()
    if comp not in ("MERGE", "APPEND", "REPLACE"):
        raise BmlError(f"{node.where('composition')}: must be MERGE, APPEND or REPLACE, got "
                       f"{node.attrs['composition']!r}")
    return BmlBlock(bid, comp, node.attrs.get("characterId"), node)


def block_from_json(block_id: str, behaviours, *, composition: str = "MERGE", speech=None) -> BmlBlock:
    """A block from the ``behave`` op's JSON form (``fapstream.wire.Behave``), as if parsed from XML.

    *behaviours*: maps with ``element``, ``id`` and the element's attributes (strings);
    *speech*: ``{"id", "parts": [{"text": ...} | {"sync": id}], "start"?}`` or a ``wire.BehaveSpeech``.
    Errors name the JSON path (``$.behaviours[2]: <head> attribute 'repetition': ...``).
    """
    import msgspec

    def get(obj, key):
        v = obj.get(key) if isinstance(obj, dict) else getattr(obj, key, None)
        return None if v is msgspec.UNSET else v

    root = BmlNode("bml", BML_NS, {"id": block_id, "composition": composition}, 0, 0, path="$")
    if speech is not None:
        attrs = {"id": get(speech, "id")}
        if get(speech, "start") is not None:
            attrs["start"] = str(get(speech, "start"))
        sp = BmlNode("speech", BML_NS, attrs, 0, 0, path="$.speech")
        text = BmlNode("text", BML_NS, {}, 0, 0, path="$.speech.parts")
        for k, piece in enumerate(get(speech, "parts") or ()):
            t, mid = get(piece, "text"), get(piece, "sync")
            if (t is None) == (mid is None):
                raise BmlError(f"$.speech.parts[{k}]: a part is either 'text' or 'sync', not both or neither")
            if t is not None:
                text.children.append(str(t))
            else:
                text.children.append(BmlNode("sync", BML_NS, {"id": str(mid)}, 0, 0,
                                             path=f"$.speech.parts[{k}]"))
        sp.children.append(text)
        root.children.append(sp)
    for i, b in enumerate(behaviours):
        where = f"$.behaviours[{i}]"
        if not isinstance(b, dict) or not isinstance(b.get("element"), str):
            raise BmlError(f"{where}: a behaviour is a map with an 'element' (faceLexeme, head, ...)")
        for k, v in b.items():
            if not isinstance(v, str):
                raise BmlError(f"{where}.{k}: attribute values are strings (as in XML), got {type(v).__name__}")
        attrs = {k: v for k, v in b.items() if k != "element"}
        root.children.append(BmlNode(b["element"], BML_NS, attrs, 0, 0, path=where))
    if composition.upper() not in ("MERGE", "APPEND", "REPLACE"):
        raise BmlError(f"$.composition: must be MERGE, APPEND or REPLACE, got {composition!r}")
    return BmlBlock(block_id, composition.upper(), None, root)


# ------------------------------------------------------------------ realization

UNSUPPORTED_CORE = ("gesture", "pointing", "posture", "postureShift", "locomotion", "constraint")
# element -> (status, what this realizer does); docs/behaviour.md is written from this table
ELEMENT_SUPPORT: Mapping[str, tuple[str, str]] = {
    "bml": ("supported", "composition MERGE/APPEND/REPLACE; characterId read and ignored (one face)"),
    "speech": ("supported", "<text> with <sync id> markers, word-level times; several play one after another"),
    "faceLexeme": ("supported", "all 17 BML 1.0 lexemes; amount scales; attackPeak = ready"),
    "faceFacs": ("supported", "au in shapes.AU_FAPS, side LEFT/RIGHT/BOTH, amount"),
    "faceShift": ("supported", "a held faceLexeme (or MPEG-4 expression via lexeme=JOY..)"),
    "head": ("supported", "lexeme NOD/SHAKE (+TILT extension), repetition, amount"),
    "headDirectionShift": ("partial", "target as a direction or yaw,pitch degrees; scene objects -> ahead"),
    "gaze": ("partial", "influence EYES, HEAD/NECK (head 60 %, eyes the rest); SHOULDER/WAIST/WHOLE as HEAD + "
                        "warning; targets: directions or angles, scene objects -> ahead + warning"),
    "gazeShift": ("partial", "as gaze, held"),
    "wait": ("supported", "a behaviour with only start/end (duration in seconds)"),
    "required": ("partial", "children realized as ordinary behaviours"),
    "gesture": ("ignored", "warningFeedback: a face has no arms"),
    "pointing": ("ignored", "warningFeedback"),
    "posture": ("ignored", "warningFeedback"),
    "postureShift": ("ignored", "warningFeedback"),
    "locomotion": ("ignored", "warningFeedback"),
    "constraint": ("ignored", "warningFeedback: use sync references instead"),
    "fs:vocalisation": ("supported", "extension: laugh, ehe, hmm, aha, oh with their sound and face"),
}

# default phase durations (s): attack, sustain, release. Facial displays last about
# 0.5-4 s (Ekman 1979); a saccade's attack is short (< 100 ms for small angles).
_FACE_PHASES = (0.25, 0.8, 0.3)
_GAZE_PHASES = (0.12, 1.0, 0.15)
_SHIFT_ATTACK = {"faceShift": 0.35, "gazeShift": 0.12, "headDirectionShift": 0.4}
_AHEAD = frozenset({"AHEAD", "CAMERA", "USER", "INTERLOCUTOR", "FRONT"})
# gaze influence -> the head's share of the turn (the eyes take the rest). Beyond ~15 degrees
# people turn the head with the eyes; with the head involved it takes most of a large shift
# (Freedman & Sparks 1997, eye-head coordination in gaze shifts).
_HEAD_SHARE = {"EYES": 0.0, "HEAD": 0.6, "NECK": 0.6, "SHOULDER": 0.7, "WAIST": 0.7, "WHOLE": 0.7}
_REF = re.compile(r"^\s*(?:(?P<a>[A-Za-z_][\w.-]*?):)?(?P<b>[A-Za-z_][\w.-]*?)(?::(?P<c>[A-Za-z_][\w.-]*?))?"
                  r"\s*(?:(?P<sign>[+-])\s*(?P<off>\d+(?:\.\d*)?|\.\d+))?\s*$")
_ALIASES = {"attackPeak": "ready"}


@dataclass(frozen=True)
class FeedbackItem:
    """One BML feedback message, times in ns from the block start (``t_ns``)."""

    kind: str            # "blockProgress" | "syncPointProgress" | "warningFeedback"
    block: str
    id: str              # BML id: "bml1:start", "bml1:h1:stroke", or the warning's subject
    t_ns: int
    behaviour: str | None = None
    sync: str | None = None
    warning: str | None = None   # warning type (BML: e.g. "UNSUPPORTED_BEHAVIOR")
    text: str | None = None


@dataclass
class Realization:
    """A realized block: behaviours (times from the block start), the speech request, feedback."""

    block: BmlBlock
    behaviours: list[Behaviour]
    speech: object | None            # the block's speech (an Animation, every <speech> placed) or None
    speech_start_ns: int             # always 0: the speech Animation is placed in block time
    syncs: dict[str, dict[str, int]]  # behaviour id -> sync name -> ns
    feedback: list[FeedbackItem]
    duration_ns: int


def _secs(node: BmlNode, attr: str, default: float, lo: float = 0.0, hi: float = 3600.0) -> float:
    raw = node.attrs.get(attr)
    if raw is None:
        return default
    try:
        v = float(raw)
    except ValueError:
        raise BmlError(f"{node.where(attr)}: {raw!r} is not a number") from None
    if not (math.isfinite(v) and lo <= v <= hi):
        raise BmlError(f"{node.where(attr)}: {raw!r} is outside {lo:g}..{hi:g}")
    return v


def _text_parts(speech: BmlNode) -> tuple[str, list[tuple[str, str]]]:
    """(full text, [(marker id, text before it)]) of a <speech>'s <text>."""
    text_nodes = [c for c in speech.children if isinstance(c, BmlNode) and c.tag == "text"]
    if not text_nodes:
        raise BmlError(f"{speech.where()}: <speech> needs a <text> child")
    parts: list[str] = []
    marks: list[tuple[str, str]] = []
    for c in text_nodes[0].children:
        if isinstance(c, str):
            parts.append(c)
        elif c.tag == "sync":
            mid = c.attrs.get("id")
            if not mid:
                raise BmlError(f"{c.where('id')}: <sync> needs an id")
            marks.append((mid, "".join(parts)))
        else:
            parts.append("".join(x for x in c.children if isinstance(x, str)))
    return "".join(parts), marks


def _word_times(full, marks, lang, make_utterance) -> dict[str, int]:
    """Marker -> ns: the start of the first phone after the marker's text prefix.

    The front end is run on each prefix: its number of non-pause phones says where
    the marker falls among the full utterance's phones (a word-level time).
    """
    segs = [s for s in full.segments if s.phone not in ("#", "$")]
    out = {}
    for mid, prefix in marks:
        k = 0
        if re.search(r"\w", prefix):
            try:
                pre = make_utterance(prefix)
                k = sum(1 for s in pre.segments if s.phone not in ("#", "$"))
            except ValueError:
                k = 0
        if not segs:
            out[mid] = 0
        elif k >= len(segs):
            out[mid] = segs[-1].end_ns
        else:
            out[mid] = segs[k].start_ns
    return out


def _direction(node: BmlNode, warn: Callable[[str, str], None]) -> tuple[float, float]:
    """(yaw, pitch) degrees of a gaze/head target + offset."""
    yaw = pitch = 0.0
    target = node.attrs.get("target", "AHEAD").strip()
    m = re.fullmatch(r"\s*(-?\d+(?:\.\d*)?)\s*,\s*(-?\d+(?:\.\d*)?)\s*", target)
    if m:
        yaw, pitch = float(m.group(1)), float(m.group(2))
    elif target.upper() in GAZE_DIRECTIONS:
        dx, dy = GAZE_DIRECTIONS[target.upper()]
        yaw, pitch = 15.0 * dx, 15.0 * dy
    elif target.upper() not in _AHEAD:
        warn("UNKNOWN_TARGET", f"target {target!r} is a scene object; a face-only realizer looks ahead")
    if "offsetAngle" in node.attrs or "offsetDirection" in node.attrs:
        ang = _secs(node, "offsetAngle", 10.0, -90.0, 90.0)
        d = node.attrs.get("offsetDirection", "RIGHT").upper()
        if d not in GAZE_DIRECTIONS:
            raise BmlError(f"{node.where('offsetDirection')}: {d!r} is not one of "
                           f"{', '.join(GAZE_DIRECTIONS)}")
        dx, dy = GAZE_DIRECTIONS[d]
        yaw += ang * dx
        pitch += ang * dy
    return max(-45.0, min(45.0, yaw)), max(-35.0, min(35.0, pitch))


@dataclass
class _Item:
    node: BmlNode
    id: str
    template: dict[str, float]       # sync -> seconds from the behaviour's own start
    make: Callable[[SyncPoints], Behaviour | None]
    constraints: dict[str, str]      # sync -> reference text
    extra: dict[str, float] = field(default_factory=dict)  # speech markers (s from speech start)
    realized: bool = True            # False: timed (others may refer to it) but not shown, no progress


def _template(attack: float, sustain: float, release: float) -> dict[str, float]:
    ready = attack
    relax = attack + sustain
    stroke = (ready + relax) / 2
    return dict(start=0.0, ready=ready, strokeStart=ready, stroke=stroke, strokeEnd=relax, relax=relax,
                end=relax + release)


def realize(block: BmlBlock, *, lang: str = "cs", fps: float = 25.0, synthesize=None,
            engine: str = "rules", model="targets", rate: float = 1.0) -> Realization:
    """Resolve a parsed block into behaviours, speech and feedback (times from the block start)."""
    from ..synth import synthesize as default_synth
    synth = synthesize or default_synth
    warnings: list[FeedbackItem] = []

    def warn(kind: str, subject: str, text: str) -> None:
        warnings.append(FeedbackItem("warningFeedback", block.id, subject, 0, warning=kind, text=text))

    items: dict[str, _Item] = {}
    speeches: list[tuple[str, object]] = []   # (id, Animation) in document order
    vocal_faces: dict[str, list[Behaviour]] = {}   # fs:vocalisation id -> its face (times from its start)
    pending = [c for c in block.node.children if isinstance(c, BmlNode)]
    while pending:
        node = pending.pop(0)
        if node.tag == "required" and node.ns == BML_NS:
            pending[:0] = [c for c in node.children if isinstance(c, BmlNode)]
            continue
        bid = node.attrs.get("id")
        cons = {}
        for k, v in node.attrs.items():
            name = _ALIASES.get(k, k)
            if name in SYNC_NAMES:
                cons[name] = v
        is_vocal = node.ns == FAPSTREAM_NS and node.tag == "vocalisation"
        if (node.ns != BML_NS and not is_vocal) or node.tag in UNSUPPORTED_CORE:
            why = (f"extension element in namespace {node.ns} ignored" if node.ns != BML_NS
                   else "is not realized by a face")
            warn("UNSUPPORTED_BEHAVIOR", f"{block.id}:{bid or node.tag}", f"{node.where()} {why}")
            if bid and bid not in items and bid != block.id:
                # keep its timing (default durations) so references to it still resolve
                items[bid] = _Item(node, bid, _template(*_FACE_PHASES), lambda sp: None, cons, realized=False)
            continue
        if not bid:
            raise BmlError(f"{node.where('id')}: a behaviour needs an id")
        if bid in items or bid == block.id:
            raise BmlError(f"{node.where('id')}: duplicate id {bid!r}")
        item = None if is_vocal else _build(node, bid, block, warn)
        if item is None and (node.tag == "speech" or is_vocal):
            if is_vocal:
                from .nonverbal import NONVERBAL
                name = node.attrs.get("name", "")
                if name not in NONVERBAL or lang not in NONVERBAL[name][0]:
                    warn("UNKNOWN_LEXEME", f"{block.id}:{bid}", f"{node.where('name')}: no vocalisation "
                         f"{name!r} in {lang!r} (known: {', '.join(NONVERBAL)}); skipped")
                    items[bid] = _Item(node, bid, _template(*_FACE_PHASES), lambda sp: None, cons, realized=False)
                    continue
                full, marks, builder = NONVERBAL[name][0][lang], [], NONVERBAL[name][1]
            else:
                full, marks = _text_parts(node)
                builder = None
            if not re.search(r"\w", full):
                raise BmlError(f"{node.where()}: <speech> has no words")
            try:
                anim = synth(full, lang=lang, fps=fps, model=model, engine=engine, rate=rate)
            except ValueError as e:
                raise BmlError(f"{node.where()}: {e}") from None
            if builder is not None:
                vocal_faces[bid] = builder(anim)
            from ..frontend import text_to_utterance
            times = _word_times(anim.utterance, marks, lang,
                                lambda s: text_to_utterance(s, lang=lang, engine=engine, rate=rate))
            dur = anim.duration_ns / NS_PER_S
            tmpl = dict(start=0.0, ready=0.0, strokeStart=0.0, stroke=0.0, strokeEnd=dur, relax=dur,
                        end=dur)
            start_cons = {k: v for k, v in cons.items() if k == "start"}
            if not start_cons and speeches:
                # one voice: an unconstrained <speech> follows the one before it
                start_cons = {"start": f"{speeches[-1][0]}:end"}
            item = _Item(node, bid, tmpl, lambda sp: None, start_cons,
                         {m: t / NS_PER_S for m, t in times.items()})
            speeches.append((bid, anim))
        elif item is None:
            continue
        else:
            item.constraints = cons
        items[bid] = item

    # resolve constraints: DFS over behaviours, refusing cycles with the chain named
    resolved: dict[str, dict[str, float]] = {}
    visiting: list[str] = []

    def ref_time(item: _Item, sync: str, ref: str) -> float:
        try:
            v = float(ref)
        except ValueError:
            pass
        else:
            if not (math.isfinite(v) and abs(v) <= MAX_BLOCK_S):
                raise BmlError(f"{item.node.where(sync)}: {ref!r} is outside ±{MAX_BLOCK_S:g} s")
            return v
        m = _REF.match(ref)
        if not m:
            raise BmlError(f"{item.node.where(sync)}: {ref!r} is not a time or a sync reference "
                           "(beh:sync, beh:sync+0.3)")
        a, b, c = m.group("a"), m.group("b"), m.group("c")
        off = float(m.group("off") or 0) * (-1 if m.group("sign") == "-" else 1)
        if abs(off) > MAX_BLOCK_S:
            raise BmlError(f"{item.node.where(sync)}: {ref!r}: the offset is outside ±{MAX_BLOCK_S:g} s")
        if c is not None:          # blk:beh:sync
            if a != block.id:
                raise BmlError(f"{item.node.where(sync)}: {ref!r} refers to block {a!r}; only this "
                               f"block ({block.id!r}) can be referenced offline")
            beh, point = b, c
        elif a is None:
            raise BmlError(f"{item.node.where(sync)}: {ref!r} is not a sync reference (beh:sync)")
        else:
            beh, point = a, b
        if beh == block.id and beh not in items:
            if point == "start":
                return 0.0 + off
            raise BmlError(f"{item.node.where(sync)}: {ref!r}: a block reference must be {beh}:start")
        if beh not in items:
            raise BmlError(f"{item.node.where(sync)}: {ref!r} refers to {beh!r}, which is not a "
                           f"behaviour of block {block.id!r}")
        times = resolve(items[beh])
        point = _ALIASES.get(point, point)
        if point in times:
            return times[point] + off
        raise BmlError(f"{item.node.where(sync)}: {ref!r}: {beh!r} has no sync point {point!r} "
                       f"(it has {', '.join(times)})")

    def resolve(item: _Item) -> dict[str, float]:
        if item.id in resolved:
            return resolved[item.id]
        if item.id in visiting:
            chain = " -> ".join(visiting[visiting.index(item.id):] + [item.id])
            raise BmlError(f"{item.node.where()}: cyclic sync references: {chain}")
        visiting.append(item.id)
        given = {s: ref_time(item, s, r) for s, r in item.constraints.items()}
        visiting.pop()
        times = _fit(item, given, warn)
        resolved[item.id] = times
        return times

    for it in items.values():
        resolve(it)

    # lay out: the block starts at its earliest behaviour (nothing before t = 0)
    # (what is not realized is timed for references, but neither starts nor lengthens the block)
    shown = [resolved[b] for b, it in items.items() if it.realized]
    earliest = min((t["start"] for t in shown), default=0.0)
    latest = max((max(t.values()) for t in shown), default=0.0)
    if latest - min(earliest, 0.0) > MAX_BLOCK_S:
        raise BmlError(f"{block.node.where()}: block {block.id!r} would last {latest - min(earliest, 0.0):.6g} s; "
                       f"at most {MAX_BLOCK_S:g} s: split it")
    shift = -earliest if earliest < 0 else 0.0
    behaviours: list[Behaviour] = []
    syncs: dict[str, dict[str, int]] = {}
    fb: list[tuple[int, int, int, FeedbackItem]] = []
    speech_ids = {sid for sid, _a in speeches}
    for order, (bid, it) in enumerate(items.items()):
        t = {k: round((v + shift) * NS_PER_S) for k, v in resolved[bid].items()}
        syncs[bid] = t
        if bid in vocal_faces:
            import dataclasses
            behaviours += [dataclasses.replace(b, id=f"{bid}.{b.id}", sync=b.sync.shifted(t["start"]))
                           for b in vocal_faces[bid]]
        if bid not in speech_ids:
            sp = SyncPoints(*(t[n] for n in SYNC_NAMES))
            b = it.make(sp)
            if isinstance(b, list):
                behaviours += b
            elif b is not None:
                behaviours.append(b)
        if not it.realized:
            continue
        for rank, name in enumerate(list(SYNC_NAMES) + sorted(set(t) - set(SYNC_NAMES), key=t.get)):
            fb.append((t[name], 1, order * 100 + rank,
                       FeedbackItem("syncPointProgress", block.id, f"{block.id}:{bid}:{name}", t[name],
                                    behaviour=bid, sync=name)))
    end_ns = max([0] + [syncs[b]["end"] for b, it in items.items() if it.realized])
    fb.append((0, 0, 0, FeedbackItem("blockProgress", block.id, f"{block.id}:start", 0)))
    fb.append((end_ns, 2, 0, FeedbackItem("blockProgress", block.id, f"{block.id}:end", end_ns)))
    fb.sort(key=lambda x: (x[0], x[1], x[2]))
    feedback = warnings + [f for *_k, f in fb]
    speech = _place_speech(speeches, syncs, items, synth, fps=fps, model=model)
    return Realization(block, behaviours, speech, 0, syncs, feedback, end_ns)


def _place_speech(speeches, syncs, items, synth, *, fps, model):
    """One Animation with every <speech> at its resolved start (pauses between); None without speech."""
    if not speeches:
        return None
    placed = sorted(((syncs[sid]["start"], sid, anim) for sid, anim in speeches), key=lambda x: x[0])
    if len(placed) == 1 and placed[0][0] == 0:
        return placed[0][2]
    import numpy as np

    from ..utterance import AudioClip, Utterance
    from ..wire import Segment
    segs: list = []
    pcm: list = []
    rate_hz = None
    end = 0
    for start, sid, anim in placed:
        u = anim.utterance
        if start < end:
            prev = next(p for p in placed if syncs[p[1]]["end"] == end)[1]
            raise BmlError(f"{items[sid].node.where('start')}: <speech> {sid!r} starts at {start / 1e9:.3f} s, "
                           f"before {prev!r} ends ({end / 1e9:.3f} s): one voice speaks one text at a time")
        if start > end:
            segs.append(Segment("$", end, start - end))
        segs += [Segment(x.phone, x.start_ns + start, x.dur_ns) for x in u.segments]
        if u.audio is not None:
            rate_hz = rate_hz or u.audio.rate
            if u.audio.rate != rate_hz:
                raise BmlError(f"{items[sid].node.where()}: speech audio at {u.audio.rate} Hz and {rate_hz} Hz")
            have = sum(len(x) for x in pcm)
            want = start * rate_hz // NS_PER_S
            pcm.append(np.zeros(max(0, want - have), dtype=np.int16))
            pcm.append(u.audio.samples.reshape(-1))
        end = start + u.duration_ns
    audio = AudioClip(np.concatenate(pcm), rate_hz) if rate_hz else None
    first = placed[0][2]
    lang = first.utterance.lang
    text = " ".join(a.utterance.text or "" for _s, _i, a in placed).strip() or None
    utt = Utterance(lang, tuple(segs), text, audio)
    return synth(utt, lang=lang, fps=fps, model=first.model if first.model is not None else model)


def _fit(item: _Item, given: dict[str, float], warn) -> dict[str, float]:
    """Sync times from the template and the constrained points (piecewise-linear stretch)."""
    tmpl = item.template
    if not given:
        base = dict(tmpl)
    else:
        names = [n for n in SYNC_NAMES if n in given]
        vals = [given[n] for n in names]
        if any(b < a for a, b in zip(vals, vals[1:])):
            raise BmlError(f"{item.node.where()}: sync points out of order: "
                           + ", ".join(f"{n}={v:g}s" for n, v in zip(names, vals)))
        base = {}
        for n in SYNC_NAMES:
            tn = tmpl[n]
            if n in given:
                base[n] = given[n]
                continue
            before = [k for k in names if tmpl[k] <= tn and SYNC_NAMES.index(k) < SYNC_NAMES.index(n)]
            after = [k for k in names if tmpl[k] >= tn and SYNC_NAMES.index(k) > SYNC_NAMES.index(n)]
            if before and after:
                a, b = before[-1], after[0]
                span = tmpl[b] - tmpl[a]
                u = (tn - tmpl[a]) / span if span > 0 else 0.0
                base[n] = given[a] + u * (given[b] - given[a])
            elif before:
                base[n] = given[before[-1]] + tn - tmpl[before[-1]]
            else:
                base[n] = given[after[0]] - (tmpl[after[0]] - tn)
    for m, v in item.extra.items():
        base[m] = base["start"] + v
    return base


def _build(node: BmlNode, bid: str, block: BmlBlock, warn) -> _Item | None:
    """The template and behaviour factory of one element (None for speech, handled by the caller)."""
    tag = node.tag
    subject = f"{block.id}:{bid}"
    amount = _secs(node, "amount", 1.0, -2.0, 2.0)
    if tag == "speech":
        return None
    if tag == "wait":
        d = _secs(node, "duration", 0.0)
        return _Item(node, bid, _template(0.0, d, 0.0), lambda sp: None, {})
    if tag in ("faceLexeme", "faceShift"):
        lex = node.attrs.get("lexeme", "").upper()
        if lex in FACE_LEXEMES:
            channel, shape = FACE_LEXEMES[lex]
            kind = f"faceLexeme:{lex}"
        elif lex.lower() in EXPRESSIONS:
            channel, shape, kind = "expression", dict(EXPRESSIONS[lex.lower()]), f"expression:{lex.lower()}"
        else:
            warn("UNKNOWN_LEXEME", subject, f"{node.where('lexeme')}: unknown face lexeme {lex!r}; "
                 f"skipped (known: {', '.join(FACE_LEXEMES)} and MPEG-4 {', '.join(e.upper() for e in EXPRESSIONS)})")
            return _Item(node, bid, _template(*_FACE_PHASES), lambda sp: None, {}, realized=False)
        if tag == "faceShift":
            # a shift is held: it overrides the expression layer (one facial state at a time)
            a = _SHIFT_ATTACK["faceShift"]
            return _Item(node, bid, _template(a, 0.0, 0.0),
                         lambda sp: Shift(bid, "expression", sp, amount, kind, shape=shape), {})
        return _Item(node, bid, _template(*_FACE_PHASES),
                     lambda sp: Pulse(bid, channel, sp, amount, kind, shape=shape), {})
    if tag == "faceFacs":
        raw = node.attrs.get("au", "")
        side = node.attrs.get("side", "BOTH").upper()
        if side not in ("LEFT", "RIGHT", "BOTH"):
            raise BmlError(f"{node.where('side')}: must be LEFT, RIGHT or BOTH, got {side!r}")
        try:
            au = int(raw)
        except ValueError:
            au = -1
        if au not in AU_FAPS:
            warn("UNKNOWN_AU", subject, f"{node.where('au')}: action unit {raw!r} is not in the AU table; "
                 "skipped")
            return _Item(node, bid, _template(*_FACE_PHASES), lambda sp: None, {}, realized=False)
        shape = au_shape(au, side)
        channel = "head" if au in range(51, 59) else "gaze" if au in range(61, 65) else "expression"
        if au == 45 or au == 46:
            from .behaviours import Blink
            return _Item(node, bid, _template(0.08, 0.02, 0.12),
                         lambda sp: Blink(bid, "lids", sp, amount, f"faceFacs:{au}", shape=shape), {})
        return _Item(node, bid, _template(*_FACE_PHASES),
                     lambda sp: Pulse(bid, channel, sp, amount, f"faceFacs:{au}", shape=shape), {})
    if tag == "head":
        lex = node.attrs.get("lexeme", "").upper()
        if lex not in HEAD_LEXEMES:
            warn("UNKNOWN_LEXEME", subject, f"{node.where('lexeme')}: unknown head lexeme {lex!r}; skipped "
                 f"(known: {', '.join(HEAD_LEXEMES)})")
            return _Item(node, bid, _template(*_FACE_PHASES), lambda sp: None, {}, realized=False)
        fap, amp, cycle, form = HEAD_LEXEMES[lex]
        rep_raw = node.attrs.get("repetition", "1")
        try:
            rep = int(rep_raw)
        except ValueError:
            raise BmlError(f"{node.where('repetition')}: {rep_raw!r} is not a whole number") from None
        if not 1 <= rep <= 50:
            raise BmlError(f"{node.where('repetition')}: {rep} is outside 1..50")
        dur = rep * cycle
        first_peak = cycle / 2 if form == "hump" else cycle / 4
        last_peak = dur - cycle / 2 if form == "hump" else dur - cycle / 4
        tmpl = dict(start=0.0, ready=first_peak / 2, strokeStart=first_peak / 2, stroke=first_peak,
                    strokeEnd=first_peak + cycle / 4, relax=max(last_peak, first_peak + cycle / 4), end=dur)
        return _Item(node, bid, tmpl,
                     lambda sp: Oscillation(bid, "head", sp, amount, f"head:{lex}", fap=fap, amplitude=amp,
                                            repetitions=rep, form=form), {})
    if tag in ("gaze", "gazeShift", "headDirectionShift"):
        infl = node.attrs.get("influence", "EYES").upper()
        if infl not in _HEAD_SHARE:
            raise BmlError(f"{node.where('influence')}: must be one of {', '.join(_HEAD_SHARE)}, got {infl!r}")
        yaw, pitch = _direction(node, lambda k, t: warn(k, subject, f"{node.where('target')}: {t}"))
        head_share = 1.0 if tag == "headDirectionShift" else _HEAD_SHARE[infl]
        if infl in ("SHOULDER", "WAIST", "WHOLE"):
            warn("PARTIAL_BEHAVIOR", subject, f"{node.where('influence')}: influence {infl} realized with the "
                 "head and eyes (a face has no torso)")
        parts = []
        if head_share > 0:
            parts.append(("head", {49: deg_to_au(yaw * head_share), 48: deg_to_au(pitch * head_share)}))
        if head_share < 1:
            e = 1.0 - head_share
            parts.append(("gaze", {23: deg_to_au(yaw * e), 24: deg_to_au(yaw * e), 25: deg_to_au(pitch * e),
                                   26: deg_to_au(pitch * e)}))
        if tag == "gaze":
            return _Item(node, bid, _template(*_GAZE_PHASES),
                         lambda sp: [Pulse(bid, ch, sp, amount, "gaze", shape=sh) for ch, sh in parts], {})
        a = _SHIFT_ATTACK[tag] if head_share == 0 else _SHIFT_ATTACK["headDirectionShift"]
        return _Item(node, bid, _template(a, 0.0, 0.0),
                     lambda sp: [Shift(bid, ch, sp, amount, tag, shape=sh) for ch, sh in parts], {})
    warn("UNSUPPORTED_BEHAVIOR", subject, f"{node.where()} is not a BML 1.0 core behaviour; ignored")
    return None
