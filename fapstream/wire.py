"""Wire protocol v1: the messages, their encoding and one typed decoder per socket.

This module *is* the public contract of DESIGN §6 (``docs/protocol.md`` explains
it for implementers in other languages; ``schemas/`` holds a JSON Schema per
message and golden msgpack vectors).

Data socket (PUB): two-frame messages ``[topic, payload]`` with topic
``"<stream>/<channel>"``, channel ``frame`` (``Frame``), ``event`` (``Hello``,
``UtteranceMsg``, ``End``, ``Heartbeat``) or ``audio`` (``Audio``).
Control socket (REP): single-frame requests (``Say``, ``PhonemesReq``,
``Cancel``, ``Status``, ``Ping``) and untagged ``{"ok": ...}`` replies.

Encoding: msgpack maps, ``type`` (or ``op``) first, ``v`` second, then the
fields in declaration order; shortest integers; floats as float64; unset
optional fields absent. Decoding accepts any key order, float32 or float64 and
ignores unknown keys; anything else invalid raises ``DecodeError`` naming the
field (``$.fap``, ``$.tongue[3]`` ...). ``utt``/``seq``/``session`` are uint64;
every ``*_ns`` time is int64 nanoseconds (non-negative except ``wall_ns``).
Replies are untagged, so ``decode_reply(op, data)`` picks the type from the
request's ``op``.

>>> enc = Encoder()
>>> f = make_frame(stream="s", utt=1, seq=0, t_ns=0, pts_ns=5, wall_ns=6, fap={3: 120})
>>> int(FRAME_DECODER.decode(enc.encode(f)).fap_values()[2])
120

Next: ``fapstream.transport`` (sockets), ``fapstream.log`` (``.faplog`` files).
"""
from __future__ import annotations

import math
import re
import sys
from dataclasses import dataclass
from typing import Annotated, Any, Iterable, Literal, Mapping, Union

import msgspec
import numpy as np

from .errors import DecodeError
from .fap import N_FAPS
from .protocol import (MAX_AUDIO_PCM, MAX_CONTROL_MESSAGE, MAX_CONTROL_REQUEST, MAX_DATA_MESSAGE, MAX_NAME,
                       MAX_BML_BYTES, MAX_NAMES, MAX_SEGMENTS, MAX_TEXT)

__all__ = [
    "PROTOCOL_VERSION", "MAX_DATA_MESSAGE", "MAX_CONTROL_MESSAGE", "MAX_CONTROL_REQUEST",
    "MAX_AUDIO_PCM", "STREAM_RE", "CHANNELS", "FAP_BYTES", "MASK_BYTES",
    "Segment", "Frame", "Hello", "UtteranceMsg", "End", "Heartbeat", "Audio", "Feedback",
    "Say", "PhonemesReq", "AudioIn", "Cancel", "Status", "Ping", "BmlReq", "Behave", "BehaveSpeech",
    "SpeechPart", "Signs", "SignItem", "SignAction",
    "OkSay", "OkBehave", "OkStatus", "OkPing", "OkCancel", "ErrorReply",
    "Event", "DataMessage", "Request", "Reply",
    "Encoder", "Decoder", "FRAME_DECODER", "EVENT_DECODER", "AUDIO_DECODER", "DATA_DECODER",
    "REQUEST_DECODER", "REPLY_TYPES", "decode_reply", "topic", "subscription", "split_topic",
    "channel_of", "decoder_for_topic", "receive_decoder_for_topic", "RECEIVE_DECODERS",
    "FRAME_RECEIVE_DECODER", "make_frame", "pack_fap", "pack_mask", "unpack_mask",
    "to_builtins", "Lost",
]

PROTOCOL_VERSION = 1
FAP_BYTES = 4 * N_FAPS                 # 68 little-endian int32
MASK_BYTES = 9                         # 72 bits, FAP i -> bit (i-1) % 8 of byte (i-1) // 8
STREAM_RE = re.compile(r"[A-Za-z0-9_.-]{1,64}")
CHANNELS = ("frame", "event", "audio")

# -- field types -------------------------------------------------------------------
# Patterns end in \Z, not $: Python's $ also matches before a trailing newline,
# which would let "s\n" through as a stream name (the JSON Schemas use ECMA-262 $,
# which has no such exception; schemas/README.md says how a Python validator copes).
U64 = Annotated[int, msgspec.Meta(ge=0)]  # utt, seq, session, counters; msgpack ints stop at 2**64 - 1
# Times are non-negative int64 nanoseconds: every language has int64, and a
# monotonic clock in ns overflows it only after 292 years of uptime.
Nanos = Annotated[int, msgspec.Meta(ge=0, le=2**63 - 1)]
WallNs = Annotated[int, msgspec.Meta(ge=-(2**63), le=2**63 - 1)]  # wall clock: may precede 1970
StreamName = Annotated[str, msgspec.Meta(pattern=rf"^{STREAM_RE.pattern}\Z")]
Version = Literal[1]
FapBin = Annotated[bytes, msgspec.Meta(min_length=FAP_BYTES, max_length=FAP_BYTES)]
MaskBin = Annotated[bytes, msgspec.Meta(min_length=MASK_BYTES, max_length=MASK_BYTES)]
NameList = Annotated[list[Annotated[str, msgspec.Meta(min_length=1, max_length=MAX_NAME)]],
                     msgspec.Meta(max_length=MAX_NAMES)]
FloatList = Annotated[list[float], msgspec.Meta(max_length=MAX_NAMES)]
Lang = Annotated[str, msgspec.Meta(pattern=r"^[a-z]{2,3}(-[A-Za-z0-9]{1,8})?\Z")]
Phone = Annotated[str, msgspec.Meta(min_length=1, max_length=8)]
VISEME_MAX = 14      # viseme selects 0..14 (0 = none), mpeg4.md §4
EXPRESSION_MAX = 6   # expression selects 0..6 (0 = neutral)
BLEND_MAX = 63       # viseme_blend and expression intensities are 6-bit


def _finite(name: str, values: list[float]) -> None:
    # Fast path: NaN and ±inf propagate through a sum, so a finite sum means
    # every value is finite (an overflowing sum falls through to the loop).
    if math.isfinite(sum(values)):
        return
    for i, x in enumerate(values):
        if not math.isfinite(x):
            raise ValueError(f"$.{name}[{i}]: {x} is not finite")


_FLOAT = {float}
_isfinite = math.isfinite
_ZERO8 = bytes(8)


def _floats(obj: Any, name: str) -> None:
    """Make a float-list field hold floats (so it is encoded as float64), then check it."""
    values = getattr(obj, name)
    if not values:
        return
    if not set(map(type, values)) <= _FLOAT:  # decoded lists always pass; built ones may hold ints
        values = [float(x) for x in values]
        msgspec.structs.force_setattr(obj, name, values)
    _finite(name, values)


def _float(obj: Any, name: str) -> None:
    """Make a float field a float (ints would be encoded as msgpack ints), then check it."""
    x = getattr(obj, name)
    if type(x) is not float:
        x = float(x)
        msgspec.structs.force_setattr(obj, name, x)
    if not math.isfinite(x):
        raise ValueError(f"$.{name}: {x} is not finite")


def _unique(name: str, names: list[str]) -> None:
    seen = set()
    for i, n in enumerate(names):
        if n in seen:
            raise ValueError(f"$.{name}[{i}]: {n!r} appears twice")
        seen.add(n)


class Segment(msgspec.Struct, frozen=True, forbid_unknown_fields=False):
    """One phone with its timing: ``{"phone", "start_ns", "dur_ns"}`` (media time)."""

    phone: Phone
    start_ns: Nanos
    dur_ns: Nanos

    @property
    def end_ns(self) -> int:
        return self.start_ns + self.dur_ns


_TAGGED = dict(tag_field="type", frozen=True)


class Frame(msgspec.Struct, tag="frame", **_TAGGED):
    """One animation frame (channel ``frame``).

    ``fap``: 68 LE int32, slot *i* = FAP *i*+1 (slots 0-1 always 0); ``mask``: 9
    bytes, bit set = FAP driven by this producer (bits for FAP 1/2 say whether
    ``viseme``/``expression`` are valid). ``tongue``/``artic`` are named in
    ``Hello.tongue_names``/``artic_names``.
    """

    v: Version
    stream: StreamName
    utt: U64
    seq: U64
    t_ns: Nanos
    pts_ns: Nanos
    wall_ns: WallNs
    fap: FapBin
    mask: MaskBin
    viseme: Annotated[list[Annotated[int, msgspec.Meta(ge=0, le=BLEND_MAX)]],
                      msgspec.Meta(min_length=3, max_length=3)]
    expression: Annotated[list[Annotated[int, msgspec.Meta(ge=0, le=BLEND_MAX)]],
                          msgspec.Meta(min_length=4, max_length=4)]
    tongue: FloatList
    artic: FloatList | msgspec.UnsetType = msgspec.UNSET
    phone: Phone | msgspec.UnsetType = msgspec.UNSET

    def __post_init__(self) -> None:
        # Runs on every decode (~30% of a frame's decode time before it was
        # folded): cheap combined tests over both float lists at once, the
        # per-field details (and the int -> float coercion of built frames) only
        # when one of them fails.
        vis, expr = self.viseme, self.expression
        if (not self.fap.startswith(_ZERO8) or self.mask[8] & 0xF0 or vis[0] > VISEME_MAX
                or vis[1] > VISEME_MAX or expr[0] > EXPRESSION_MAX or expr[2] > EXPRESSION_MAX):
            self._refuse()
        values = self.tongue
        artic = self.artic
        if artic is not msgspec.UNSET:
            values = values + artic
        if values:
            # finite (NaN/inf propagate through the sum; an overflowing sum of
            # finite values takes the slow path, which finds nothing wrong) and
            # exact floats (decoded lists always are; a built frame may hold ints,
            # which would be encoded as msgpack ints, or numpy floats)
            try:
                ok = _isfinite(sum(values))
            except (TypeError, OverflowError):  # a built frame with a non-number or a huge int
                ok = False
            if not ok or not _FLOAT.issuperset(map(type, values)):
                _floats(self, "tongue")
                if artic is not msgspec.UNSET:
                    _floats(self, "artic")

    def _refuse(self) -> None:
        if self.fap[:8] != _ZERO8:
            raise ValueError("$.fap: slots 0-1 (FAP 1-2) must be 0; FAP 1/2 travel in "
                             "viseme/expression")
        if self.mask[8] & 0xF0:
            raise ValueError(f"$.mask: bits 69-72 must be 0, byte 8 is 0x{self.mask[8]:02x}")
        for i in (0, 1):
            if self.viseme[i] > VISEME_MAX:
                raise ValueError(f"$.viseme[{i}]: select {self.viseme[i]} is outside 0..{VISEME_MAX}")
        for i in (0, 2):
            if self.expression[i] > EXPRESSION_MAX:
                raise ValueError(f"$.expression[{i}]: select {self.expression[i]} is outside "
                                 f"0..{EXPRESSION_MAX}")

    # -- convenience views (numpy) --
    def fap_values(self) -> np.ndarray:
        """The 68 FAP values as a read-only ``int32`` array (index = FAP number - 1)."""
        return np.frombuffer(self.fap, dtype="<i4")

    def driven(self) -> np.ndarray:
        """Boolean array of 68: ``driven()[n-1]`` is True when FAP *n* is driven."""
        return unpack_mask(self.mask)


# finite floats: NaN fails both bounds' comparisons, ±inf one of them (the receive path's
# test, checked in C; Frame's own __post_init__ says which value is not finite)
_FiniteFloatList = Annotated[list[Annotated[float, msgspec.Meta(ge=-sys.float_info.max, le=sys.float_info.max)]],
                             msgspec.Meta(max_length=MAX_NAMES)]


class _ReceivedFrame(Frame, tag="frame"):
    """A ``Frame`` as the subscriber's receive path decodes it (``RECEIVE_DECODERS``).

    Same fields, same bytes, same checks on what a peer sent, minus two costs that
    the receive path does not need (measured in ``docs/performance.md``):

    * ``stream`` has no pattern: the topic pinned it, and the subscriber compares it
      with its own (validated) stream name, which refuses every other value;
    * ``__post_init__`` skips the int -> float coercion of *built* frames (a decoded
      float list holds only floats) and keeps the structural checks; the finite test
      of ``tongue``/``artic`` is a bound on each float that msgspec checks in C (NaN
      and ±inf fail it). A refused payload goes through the canonical decoder, whose
      error names the field.

    ``isinstance(f, Frame)`` holds and ``==`` compares by fields with any ``Frame``;
    ``repr`` says ``Frame``.
    """

    stream: str
    tongue: _FiniteFloatList
    artic: _FiniteFloatList | msgspec.UnsetType = msgspec.UNSET

    def __post_init__(self) -> None:
        # Frame's structural checks, written for speed (a slice compare, not a method call;
        # a byte > 15 has one of bits 4-7 set): this runs on every received frame
        vis, expr = self.viseme, self.expression
        if (self.fap[:8] != _ZERO8 or self.mask[8] > 15 or vis[0] > VISEME_MAX
                or vis[1] > VISEME_MAX or expr[0] > EXPRESSION_MAX or expr[2] > EXPRESSION_MAX):
            self._refuse()

    def __eq__(self, other: object) -> bool:
        if isinstance(other, Frame):
            return msgspec.structs.astuple(self) == msgspec.structs.astuple(other)
        return NotImplemented

    def __ne__(self, other: object) -> bool:
        eq = self.__eq__(other)
        return eq if eq is NotImplemented else not eq

    __hash__ = Frame.__hash__


_ReceivedFrame.__name__ = "Frame"  # repr and error texts say what it is to the user


class Hello(msgspec.Struct, tag="hello", **_TAGGED):
    """Stream header (channel ``event``): sent on start and every second."""

    v: Version
    stream: StreamName
    session: U64
    fps: Annotated[float, msgspec.Meta(gt=0, le=1000)]
    clock: Literal["monotonic"]
    lead_ns: Annotated[int, msgspec.Meta(ge=0, le=60 * 10**9)]  # at most a minute
    tongue_names: NameList
    artic_names: NameList
    pts_ns: Nanos
    wall_ns: WallNs
    # what the producer offers beyond v1's core (DESIGN §6.1): "bml", "behave", "idle" ...
    caps: NameList | msgspec.UnsetType = msgspec.UNSET

    def __post_init__(self) -> None:
        _float(self, "fps")
        _unique("tongue_names", self.tongue_names)
        _unique("artic_names", self.artic_names)
        if self.caps is not msgspec.UNSET:
            _unique("caps", self.caps)


class UtteranceMsg(msgspec.Struct, tag="utterance", **_TAGGED):
    """An utterance starts (channel ``event``): its text and phone segments."""

    v: Version
    stream: StreamName
    utt: U64
    lang: Lang
    text: Annotated[str, msgspec.Meta(max_length=MAX_TEXT)] | None
    segments: Annotated[list[Segment], msgspec.Meta(max_length=MAX_SEGMENTS)]
    start_pts_ns: Nanos


class End(msgspec.Struct, tag="end", **_TAGGED):
    """An utterance ended (channel ``event``)."""

    v: Version
    stream: StreamName
    utt: U64
    reason: Literal["done", "cancelled", "error"]
    pts_ns: Nanos


class Heartbeat(msgspec.Struct, tag="heartbeat", **_TAGGED):
    """Liveness (channel ``event``), every 250 ms at all times."""

    v: Version
    stream: StreamName
    pts_ns: Nanos
    wall_ns: WallNs


class Audio(msgspec.Struct, tag="audio", **_TAGGED):
    """A chunk of the utterance's audio (channel ``audio``), interleaved s16le PCM."""

    v: Version
    stream: StreamName
    utt: U64
    seq: U64
    t_ns: Nanos
    pts_ns: Nanos
    rate: Annotated[int, msgspec.Meta(ge=1000, le=384000)]
    channels: Annotated[int, msgspec.Meta(ge=1, le=8)]
    format: Literal["s16le"]
    pcm: Annotated[bytes, msgspec.Meta(max_length=MAX_AUDIO_PCM)]

    def __post_init__(self) -> None:
        if len(self.pcm) % (2 * self.channels):
            raise ValueError(f"$.pcm: {len(self.pcm)} bytes is not a whole number of "
                             f"{self.channels}-channel s16le frames")


# BML feedback (DESIGN §6.1): one event type for blockProgress / syncPointProgress /
# warningFeedback, carrying the request's ids and the pts_ns at which the point is reached.
FEEDBACK_KINDS = ("blockProgress", "syncPointProgress", "warningFeedback")
BmlId = Annotated[str, msgspec.Meta(min_length=1, max_length=256)]


class Feedback(msgspec.Struct, tag="feedback", **_TAGGED):
    """BML feedback (channel ``event``): ``kind`` is the BML element name.

    ``bml`` is the block id; ``id`` the BML feedback id (``bml1:start``,
    ``bml1:h1:stroke``, or a warning's subject); ``t_ns`` is the time since the
    block start, ``pts_ns`` when it is reached on the producer's clock. Optional:
    ``behaviour`` and ``sync`` (syncPointProgress), ``warning`` (the warning's type)
    and ``text`` (its one-line description).
    """

    v: Version
    stream: StreamName
    utt: U64
    kind: Literal["blockProgress", "syncPointProgress", "warningFeedback"]
    bml: BmlId
    id: BmlId
    t_ns: Nanos
    pts_ns: Nanos
    behaviour: BmlId | msgspec.UnsetType = msgspec.UNSET
    sync: BmlId | msgspec.UnsetType = msgspec.UNSET
    warning: BmlId | msgspec.UnsetType = msgspec.UNSET
    text: Annotated[str, msgspec.Meta(max_length=1024)] | msgspec.UnsetType = msgspec.UNSET


@dataclass(frozen=True)
class Lost:
    """Local event, never on the wire: a subscriber heard nothing for ``silence_ns``
    (``fapstream.protocol.LOST_AFTER_NS``, 3 missed heartbeats); consumers relax to neutral."""

    stream: str
    silence_ns: int
    type: str = "lost"


Event = Union[Hello, UtteranceMsg, End, Heartbeat, Feedback]
DataMessage = Union[Frame, Hello, UtteranceMsg, End, Heartbeat, Audio, Feedback]

# -- control -----------------------------------------------------------------------
_OP = dict(tag_field="op", frozen=True)
Rate = Annotated[float, msgspec.Meta(ge=0.5, le=2.0)]


class Say(msgspec.Struct, tag="say", **_OP):
    """Speak ``text``; with ``audio`` the text is its transcript: aligned, the face on its timing."""

    v: Version
    text: Annotated[str, msgspec.Meta(min_length=1, max_length=MAX_TEXT)]
    lang: Lang
    rate: Rate | msgspec.UnsetType = msgspec.UNSET
    voice: Annotated[str, msgspec.Meta(max_length=64)] | msgspec.UnsetType = msgspec.UNSET
    interrupt: bool | msgspec.UnsetType = msgspec.UNSET
    # appended (schema evolution): a recording of ``text``, force-aligned (fapstream.align)
    audio: AudioIn | msgspec.UnsetType = msgspec.UNSET

    def __post_init__(self) -> None:
        if self.rate is not msgspec.UNSET:
            _float(self, "rate")


class AudioIn(msgspec.Struct, frozen=True):
    """Audio attached to a ``phonemes`` request (any length; split into chunks on send)."""

    rate: Annotated[int, msgspec.Meta(ge=1000, le=384000)]
    channels: Annotated[int, msgspec.Meta(ge=1, le=8)]
    format: Literal["s16le"]
    pcm: Annotated[bytes, msgspec.Meta(max_length=MAX_CONTROL_REQUEST)]  # the request's own limit

    def __post_init__(self) -> None:
        if len(self.pcm) % (2 * self.channels):
            raise ValueError(f"$.pcm: {len(self.pcm)} bytes is not a whole number of "
                             f"{self.channels}-channel s16le frames")


class PhonemesReq(msgspec.Struct, tag="phonemes", **_OP):
    """Bring-your-own timing: segments (and optionally audio) from a TTS, aligner or signer."""

    v: Version
    lang: Lang
    segments: Annotated[list[Segment], msgspec.Meta(min_length=1, max_length=MAX_SEGMENTS)]
    audio: AudioIn | msgspec.UnsetType = msgspec.UNSET
    interrupt: bool | msgspec.UnsetType = msgspec.UNSET


class Cancel(msgspec.Struct, tag="cancel", **_OP):
    """Stop utterance ``utt`` (absent = the current one): ramp to neutral ≤ 150 ms, ``end`` "cancelled"."""

    v: Version
    utt: U64 | msgspec.UnsetType = msgspec.UNSET


class Status(msgspec.Struct, tag="status", **_OP):
    """Ask what the producer is doing; replied with ``OkStatus``."""

    v: Version


class Ping(msgspec.Struct, tag="ping", **_OP):
    """Liveness and wall-clock probe; replied with ``OkPing``."""

    v: Version


MAX_BEHAVIOURS = 1000
Composition = Literal["MERGE", "APPEND", "REPLACE"]
AttrValue = Annotated[str, msgspec.Meta(max_length=1024)]  # BML attribute values are strings, as in XML


class BmlReq(msgspec.Struct, tag="bml", **_OP):
    """Realize a BML 1.0 block (XML text); replied with ``OkBehave``, feedback on the data socket."""

    v: Version
    bml: Annotated[str, msgspec.Meta(min_length=1, max_length=MAX_BML_BYTES)]
    lang: Lang | msgspec.UnsetType = msgspec.UNSET
    rate: Rate | msgspec.UnsetType = msgspec.UNSET

    def __post_init__(self) -> None:
        if self.rate is not msgspec.UNSET:
            _float(self, "rate")


class SpeechPart(msgspec.Struct, frozen=True):
    """One piece of ``behave`` speech: a stretch of ``text`` or a ``sync`` marker (``<sync id>``)."""

    text: Annotated[str, msgspec.Meta(max_length=MAX_TEXT)] | msgspec.UnsetType = msgspec.UNSET
    sync: BmlId | msgspec.UnsetType = msgspec.UNSET


class BehaveSpeech(msgspec.Struct, frozen=True):
    """The ``<speech>`` of a ``behave`` request: text pieces and sync markers in order."""

    id: BmlId
    parts: Annotated[list[SpeechPart], msgspec.Meta(min_length=1, max_length=4096)]
    start: AttrValue | msgspec.UnsetType = msgspec.UNSET


class Behave(msgspec.Struct, tag="behave", **_OP):
    """The behaviours of a BML block as JSON-like maps (``docs/behaviour.md``).

    Each map of ``behaviours`` is one BML element: ``element`` (``faceLexeme``,
    ``head`` ...), ``id`` and the element's attributes (``lexeme``, ``start``,
    ``amount`` ...) as strings, exactly as they would be written in XML.
    """

    v: Version
    id: BmlId
    behaviours: Annotated[list[dict[Annotated[str, msgspec.Meta(min_length=1, max_length=64)], AttrValue]],
                          msgspec.Meta(max_length=MAX_BEHAVIOURS)]
    composition: Composition | msgspec.UnsetType = msgspec.UNSET
    speech: BehaveSpeech | msgspec.UnsetType = msgspec.UNSET
    lang: Lang | msgspec.UnsetType = msgspec.UNSET
    rate: Rate | msgspec.UnsetType = msgspec.UNSET

    def __post_init__(self) -> None:
        if self.rate is not msgspec.UNSET:
            _float(self, "rate")


# Non-manual elements a sign may carry as JSON (the SiGML action element names).
SignElement = Literal["mouth_picture", "mouth_gesture", "eye_brows", "eye_lids", "nose", "head_movement",
                      "eye_gaze"]
MAX_SIGNS = 500      # signs in one request: minutes of signing
MAX_SIGML = 65536    # characters of one sign's SiGML


class SignAction(msgspec.Struct, frozen=True):
    """One non-manual action as JSON: a SiGML action element and its code (or SAMPA picture)."""

    element: SignElement
    value: Annotated[str, msgspec.Meta(min_length=1, max_length=64)]
    amount: Annotated[float, msgspec.Meta(ge=0.0, le=4.0)] | msgspec.UnsetType = msgspec.UNSET
    speed: Annotated[float, msgspec.Meta(ge=0.05, le=20.0)] | msgspec.UnsetType = msgspec.UNSET

    def __post_init__(self) -> None:
        for name in ("amount", "speed"):
            if getattr(self, name) is not msgspec.UNSET:
                _float(self, name)


class SignItem(msgspec.Struct, frozen=True):
    """One sign of a ``signs`` request: its window and its non-manual part (SiGML or JSON)."""

    gloss: Annotated[str, msgspec.Meta(min_length=1, max_length=128)]
    start_ns: Nanos
    end_ns: Nanos
    span: Annotated[int, msgspec.Meta(ge=1, le=100)] | msgspec.UnsetType = msgspec.UNSET
    sigml: Annotated[str, msgspec.Meta(max_length=MAX_SIGML)] | msgspec.UnsetType = msgspec.UNSET
    nonmanual: Annotated[list[SignAction], msgspec.Meta(max_length=64)] | msgspec.UnsetType = msgspec.UNSET

    def __post_init__(self) -> None:
        if self.end_ns <= self.start_ns:
            raise ValueError(f"$.end_ns: {self.end_ns} is not after start_ns {self.start_ns}")
        if self.sigml is not msgspec.UNSET and self.nonmanual is not msgspec.UNSET:
            raise ValueError("$: give the sign's non-manual part as sigml or as nonmanual, not both")


class Signs(msgspec.Struct, tag="signs", **_OP):
    """Non-manuals timed by a sign synthesizer: ``start_ns``/``end_ns`` from the request's start."""

    v: Version
    signs: Annotated[list[SignItem], msgspec.Meta(min_length=1, max_length=MAX_SIGNS)]
    lang: Lang | msgspec.UnsetType = msgspec.UNSET
    interrupt: bool | msgspec.UnsetType = msgspec.UNSET


Request = Union[Say, PhonemesReq, Cancel, Status, Ping, BmlReq, Behave, Signs]


class OkSay(msgspec.Struct, frozen=True):
    """Reply to ``say``/``phonemes``: the new utterance id and its (estimated) start."""

    ok: Literal[True]
    utt: U64
    start_pts_ns: Nanos


class OkBehave(msgspec.Struct, frozen=True):
    """Reply to ``bml``/``behave``: like ``OkSay`` (``utt`` 0 for a block without speech,
    laid over what is playing), plus the block's warnings as one-line strings."""

    ok: Literal[True]
    utt: U64
    start_pts_ns: Nanos
    warnings: Annotated[list[Annotated[str, msgspec.Meta(max_length=1024)]],
                        msgspec.Meta(max_length=256)] | msgspec.UnsetType = msgspec.UNSET


class OkStatus(msgspec.Struct, frozen=True):
    """Reply to ``status``: ``utt`` is the one speaking (None when idle), ``queue`` the
    ones waiting, ``dropped`` the data messages the publisher dropped since start."""

    ok: Literal[True]
    state: Literal["idle", "speaking"]
    utt: U64 | None
    queue: list[U64]
    dropped: U64


class OkPing(msgspec.Struct, frozen=True):
    """Reply to ``ping``: the producer's wall clock when it answered."""

    ok: Literal[True]
    wall_ns: WallNs


class OkCancel(msgspec.Struct, frozen=True):
    """Reply to ``cancel``: the utterance cancelled, None when nothing matched."""

    ok: Literal[True]
    utt: U64 | None


class ErrorReply(msgspec.Struct, frozen=True):
    """Reply to any request that failed: ``error`` is one line for a human."""

    ok: Literal[False]
    error: str


Reply = Union[OkSay, OkBehave, OkStatus, OkPing, OkCancel, ErrorReply]
# Replies are untagged ({"ok": ...}); the request's op says which success type to expect.
REPLY_TYPES: dict[str, type] = {"say": OkSay, "phonemes": OkSay, "cancel": OkCancel,
                                "status": OkStatus, "ping": OkPing, "bml": OkBehave, "behave": OkBehave,
                                "signs": OkSay}

# -- encoder / decoders --------------------------------------------------------------

_DATA_TYPES = (Frame, Hello, UtteranceMsg, End, Heartbeat, Audio, Feedback)
_REQUEST_TYPES = (Say, PhonemesReq, Cancel, Status, Ping, BmlReq, Behave, Signs)


def _size_limit(msg: Any) -> int:
    if isinstance(msg, _DATA_TYPES):
        return MAX_DATA_MESSAGE
    if isinstance(msg, _REQUEST_TYPES):
        return MAX_CONTROL_REQUEST
    return MAX_CONTROL_MESSAGE


class Encoder:
    """msgpack encoder for every message type; build one per socket and reuse it.

    The bytes follow the encoding rules of DESIGN §6 (msgspec writes the tag
    first, then fields in declaration order, shortest ints, float64, UNSET
    fields absent). A message over its size limit (data 64 KiB, request 4 MiB,
    reply 16 MiB) raises ``ValueError`` instead of producing bytes no peer accepts.
    """

    __slots__ = ("_enc",)

    def __init__(self) -> None:
        self._enc = msgspec.msgpack.Encoder()

    def encode(self, msg: Any) -> bytes:
        data = self._enc.encode(msg)
        if len(data) <= MAX_DATA_MESSAGE:  # the smallest limit: within every one (fast path)
            return data
        limit = _size_limit(msg)
        if len(data) > limit:
            raise ValueError(f"{type(msg).__name__} of {len(data)} bytes exceeds the "
                             f"{limit}-byte limit")
        return data

    def encode_into(self, msg: Any, buffer: bytearray, offset: int = 0) -> None:
        """Encode into *buffer* from *offset* (the buffer is resized to fit)."""
        self._enc.encode_into(msg, buffer, offset)
        limit = _size_limit(msg)
        if len(buffer) - offset > limit:
            raise ValueError(f"{type(msg).__name__} of {len(buffer) - offset} bytes exceeds "
                             f"the {limit}-byte limit")


def _never(tag_field: str) -> type:
    # A single tagged Struct decodes even when its tag key is missing; inside a
    # tagged Union the tag is required. The companion's tag is a NUL byte no
    # message uses, and if a peer sends it anyway __post_init__ refuses it.
    def refuse(self: Any) -> None:
        raise ValueError(f"$.{tag_field}: '\\x00' is not a message type")

    return msgspec.defstruct(f"_No{tag_field.title()}", [], tag="\0", tag_field=tag_field,
                             frozen=True, namespace={"__post_init__": refuse})


class Decoder:
    """A typed decoder: bytes -> one of *type_*, or ``DecodeError`` naming the field.

    Parameters
    ----------
    type_ : a message type or a Union of them.
    max_size : payloads larger than this many bytes are refused before decoding.

    Decoding accepts any key order, float32 or float64 and ignores unknown
    keys; every other deviation (wrong type, missing field, ``v`` ≠ 1, wrong
    bin length, NaN/inf, oversize array, bad stream name, unknown ``type``,
    truncated bytes, not a map, too large) is a ``DecodeError`` whose text
    starts with the field path (``$.fap: ...``).
    """

    __slots__ = ("_dec", "type", "max_size")

    def __init__(self, type_: Any, *, max_size: int = MAX_DATA_MESSAGE) -> None:
        target = type_
        config = getattr(type_, "__struct_config__", None)
        if config is not None and config.tag_field is not None:
            target = Union[type_, _never(config.tag_field)]
        self._dec = msgspec.msgpack.Decoder(target)
        self.type = type_
        self.max_size = max_size

    def decode(self, data: bytes | bytearray | memoryview) -> Any:
        if len(data) > self.max_size:
            raise DecodeError(f"$: message of {len(data)} bytes exceeds the "
                              f"{self.max_size}-byte limit")
        try:
            return self._dec.decode(data)
        except msgspec.ValidationError as e:
            raise DecodeError(_describe(str(e))) from e
        except msgspec.DecodeError as e:
            raise DecodeError(f"$: not valid msgpack: {e}") from e
        except RecursionError as e:
            # deeply nested arrays/maps under an unknown key
            raise DecodeError("$: nesting too deep") from e

    def __repr__(self) -> str:
        return f"Decoder({getattr(self.type, '__name__', self.type)!s}, max_size={self.max_size})"


_MISSING = re.compile(r"^Object missing required field `([^`]*)`$")


def _describe(msg: str) -> str:
    # msgspec says e.g. "Expected `int`, got `str` - at `$.seq`"; put the field first.
    key = re.match(r"^(.*) - at `key` in `(.*)`$", msg, re.S)  # a bad map key
    if key:
        return f"{key.group(2)}: map key: {key.group(1)}"
    m = re.match(r"^(.*) - at `(.*)`$", msg, re.S)
    where, what = (m.group(2), m.group(1)) if m else ("$", msg)
    if what.startswith("$"):        # our own __post_init__ messages name their field
        return what if where == "$" else f"{where}{what[1:]}"
    missing = _MISSING.match(what)
    if missing:
        return f"{where}.{missing.group(1)}: missing required field"
    return f"{where}: {what}"


FRAME_DECODER = Decoder(Frame)
EVENT_DECODER = Decoder(Event)
AUDIO_DECODER = Decoder(Audio)
DATA_DECODER = Decoder(DataMessage)
class _RequestDecoder(Decoder):
    """Control requests are decoded liberally (docs/protocol.md §8, "be liberal on input"):
    a whole-number float where an integer is expected (``v: 1.0``, ``utt: 3.0``,
    ``start_ns: 0.0``) is read as that integer, the way an integer is accepted
    where a float is expected (``rate: 1``). JavaScript msgpack libraries write
    every ``Number`` with a fraction part of 0 either way, so a client cannot
    always choose. Everything else stays strict. Requests are rare, so the
    two-step decode (generic, then typed) costs nothing that matters."""

    __slots__ = ("_target",)

    def __init__(self, type_: Any, *, max_size: int) -> None:
        super().__init__(type_, max_size=max_size)
        config = getattr(type_, "__struct_config__", None)
        self._target = Union[type_, _never(config.tag_field)] if config and config.tag_field else type_

    def decode(self, data: bytes | bytearray | memoryview) -> Any:
        try:
            return super().decode(data)
        except DecodeError as strict_error:
            if "got `float`" not in str(strict_error):
                raise
            try:
                return msgspec.convert(_whole_floats_to_int(msgspec.msgpack.decode(data)), self._target)
            except (msgspec.DecodeError, RecursionError):   # ValidationError is a DecodeError
                raise strict_error from None


def _whole_floats_to_int(obj: Any) -> Any:
    if type(obj) is float:  # only into the range msgpack ints can carry (int64 .. uint64)
        return int(obj) if obj.is_integer() and -2**63 <= obj < 2**64 else obj
    if type(obj) is dict:
        return {k: _whole_floats_to_int(v) for k, v in obj.items()}
    if type(obj) is list:
        return [_whole_floats_to_int(v) for v in obj]
    return obj


REQUEST_DECODER = _RequestDecoder(Request, max_size=MAX_CONTROL_REQUEST)
_BY_CHANNEL = {"frame": FRAME_DECODER, "event": EVENT_DECODER, "audio": AUDIO_DECODER}


class _ReceiveDecoder(Decoder):
    """The receive path's frame decoder: ``_ReceivedFrame`` on the fast path; a payload it
    refuses goes through the canonical decoder, so the error (or, should they ever
    disagree, the message) is exactly ``FRAME_DECODER``'s. Refusals are rare; the
    second decode costs only them."""

    __slots__ = ("canonical",)

    def __init__(self, type_: Any, canonical: Decoder) -> None:
        super().__init__(type_, max_size=canonical.max_size)
        self.canonical = canonical

    def decode(self, data: bytes | bytearray | memoryview) -> Any:
        if len(data) <= self.max_size:
            try:
                return self._dec.decode(data)
            except (msgspec.ValidationError, msgspec.DecodeError, RecursionError):
                pass
        return self.canonical.decode(data)


# What a subscriber decodes with, by topic channel. Only the frame channel (60 messages
# a second per stream) has a fast path; events and audio are rare or large.
FRAME_RECEIVE_DECODER = _ReceiveDecoder(_ReceivedFrame, FRAME_DECODER)
# The subscriber's drain loop calls the fast decoder itself (one Python call less per frame);
# on any of these errors it takes the full path, whose error names the field.
decode_frame_fast = FRAME_RECEIVE_DECODER._dec.decode
FAST_DECODE_ERRORS = (msgspec.ValidationError, msgspec.DecodeError, RecursionError)
RECEIVE_DECODERS = {"frame": FRAME_RECEIVE_DECODER, "event": EVENT_DECODER, "audio": AUDIO_DECODER}
_REPLY_DECODERS = {t: Decoder(t, max_size=MAX_CONTROL_MESSAGE) for t in set(REPLY_TYPES.values())}
_ERROR_DECODER = Decoder(ErrorReply, max_size=MAX_CONTROL_MESSAGE)


class _OkProbe(msgspec.Struct):
    ok: bool


_PROBE = Decoder(_OkProbe, max_size=MAX_CONTROL_MESSAGE)


def decode_reply(op: str, data: bytes | bytearray | memoryview) -> Any:
    """Decode the reply to a request with *op*: its ``Ok*`` struct or ``ErrorReply``.

    Raises ``DecodeError`` (naming the field) for a malformed reply and
    ``ValueError`` for an unknown *op*.
    """
    if op not in REPLY_TYPES:
        raise ValueError(f"unknown op {op!r}; expected one of {sorted(REPLY_TYPES)}")
    if _PROBE.decode(data).ok:
        return _REPLY_DECODERS[REPLY_TYPES[op]].decode(data)
    return _ERROR_DECODER.decode(data)


def topic(stream: str, channel: str) -> bytes:
    """The topic frame ``b"<stream>/<channel>"`` (validates both)."""
    if not STREAM_RE.fullmatch(stream):
        raise ValueError(f"stream name {stream!r} must match [A-Za-z0-9_.-]{{1,64}}")
    if channel not in CHANNELS:
        raise ValueError(f"channel {channel!r} must be one of {CHANNELS}")
    return f"{stream}/{channel}".encode()


def subscription(stream: str) -> bytes:
    """The subscription prefix for every channel of *stream*: ``b"<stream>/"``.

    The slash matters: ``b"s"`` alone would also match stream ``"s2"``.
    """
    return topic(stream, "frame")[: -len("frame")]


def split_topic(raw: bytes) -> tuple[str, str]:
    """``b"s/frame"`` -> ``("s", "frame")``; ``DecodeError`` for anything else."""
    try:
        text = bytes(raw).decode("utf-8")
    except UnicodeDecodeError as e:
        raise DecodeError(f"topic is not UTF-8: {bytes(raw)[:80]!r}") from e
    stream, sep, channel = text.rpartition("/")
    if not sep or not STREAM_RE.fullmatch(stream) or channel not in CHANNELS:
        raise DecodeError(f"topic {text[:80]!r} is not '<stream>/<frame|event|audio>'")
    return stream, channel


def channel_of(msg: Any) -> str:
    """The channel a message travels on."""
    if isinstance(msg, Frame):
        return "frame"
    if isinstance(msg, Audio):
        return "audio"
    if isinstance(msg, (Hello, UtteranceMsg, End, Heartbeat, Feedback)):
        return "event"
    raise TypeError(f"{type(msg).__name__} is not a data message")


def decoder_for_topic(raw_topic: bytes) -> Decoder:
    """The typed decoder for a topic's channel."""
    return _BY_CHANNEL[split_topic(raw_topic)[1]]


def receive_decoder_for_topic(raw_topic: bytes) -> Decoder:
    """The receive path's decoder for a topic's channel (``RECEIVE_DECODERS``): the caller
    must check that the decoded ``stream`` is the topic's (the frame fast path does not
    match the stream pattern again)."""
    return RECEIVE_DECODERS[split_topic(raw_topic)[1]]


# -- frame construction helpers ---------------------------------------------------------


def pack_fap(values: Mapping[int, int] | Iterable[int] | np.ndarray) -> bytes:
    """68 LE int32 from ``{fap_number: value}`` or a length-68 sequence (slots 0-1 must be 0)."""
    arr = np.zeros(N_FAPS, dtype="<i4")
    if isinstance(values, Mapping):
        for n, val in values.items():
            if not 3 <= n <= N_FAPS:
                raise ValueError(f"FAP {n}: only low-level FAPs 3..68 carry values")
            arr[n - 1] = _int32(n, val)
    else:
        src = np.asarray(values)
        if src.shape != (N_FAPS,):
            raise ValueError(f"a FAP vector has {N_FAPS} values, got shape {src.shape}")
        if np.issubdtype(src.dtype, np.floating) and not np.all(np.isfinite(src)):
            raise ValueError("FAP values must be finite")
        if np.any(np.abs(src.astype(np.float64)) > 2**31 - 1):
            bad = int(np.argmax(np.abs(src.astype(np.float64)) > 2**31 - 1)) + 1
            raise ValueError(f"FAP {bad}: {src[bad - 1]} does not fit int32")
        arr[:] = np.rint(src).astype("<i4") if np.issubdtype(src.dtype, np.floating) else src
        if arr[0] or arr[1]:
            raise ValueError("slots 0-1 (FAP 1-2) must be 0; use viseme/expression")
    return arr.tobytes()


def _int32(n: int, val: float) -> int:
    if not isinstance(val, (int, np.integer)):
        if not math.isfinite(val):
            raise ValueError(f"FAP {n}: {val} is not finite")
        val = round(val)
    if not -(2**31) <= val <= 2**31 - 1:
        raise ValueError(f"FAP {n}: {val} does not fit int32")
    return int(val)


def pack_mask(driven: Iterable[int] | np.ndarray) -> bytes:
    """9-byte mask from FAP numbers (1..68) or a boolean array of 68."""
    bits = np.zeros(MASK_BYTES * 8, dtype=bool)
    if isinstance(driven, np.ndarray) and driven.dtype == bool:
        if driven.shape != (N_FAPS,):
            raise ValueError(f"a driven-mask array has {N_FAPS} entries, got {driven.shape}")
        bits[:N_FAPS] = driven
    else:
        for n in driven:
            if not 1 <= int(n) <= N_FAPS:
                raise ValueError(f"FAP number {n} is outside 1..{N_FAPS}")
            bits[int(n) - 1] = True
    return np.packbits(bits, bitorder="little").tobytes()


def unpack_mask(mask: bytes) -> np.ndarray:
    """Boolean array of 68 from a 9-byte mask (index = FAP number - 1)."""
    return np.unpackbits(np.frombuffer(mask, dtype=np.uint8), bitorder="little")[:N_FAPS].astype(bool)


def make_frame(*, stream: str, utt: int, seq: int, t_ns: int, pts_ns: int, wall_ns: int,
               fap: Mapping[int, int] | np.ndarray | None = None,
               driven: Iterable[int] | np.ndarray | None = None,
               viseme: tuple[int, int, int] | None = None,
               expression: tuple[int, int, int, int] | None = None,
               tongue: Iterable[float] = (), artic: Iterable[float] | None = None,
               phone: str | None = None) -> Frame:
    """Build a ``Frame`` from friendly values.

    ``driven`` defaults to the FAPs given in a ``fap`` mapping (or all nonzero
    slots of an array); a given ``viseme``/``expression`` sets mask bit 1/2.
    """
    fap_bytes = pack_fap(fap if fap is not None else {})
    if driven is None:
        if isinstance(fap, Mapping):
            driven = list(fap)
        elif fap is not None:
            driven = [i + 1 for i in np.flatnonzero(np.asarray(fap))]
        else:
            driven = []
    nums = set(int(n) for n in (np.flatnonzero(driven) + 1 if isinstance(driven, np.ndarray)
                                and driven.dtype == bool else driven))
    if viseme is not None:
        nums.add(1)
    if expression is not None:
        nums.add(2)
    return Frame(
        v=1, stream=stream, utt=utt, seq=seq, t_ns=t_ns, pts_ns=pts_ns, wall_ns=wall_ns,
        fap=fap_bytes, mask=pack_mask(sorted(nums)),
        viseme=list(viseme) if viseme is not None else [0, 0, 0],
        expression=list(expression) if expression is not None else [0, 0, 0, 0],
        tongue=[float(x) for x in tongue],
        artic=msgspec.UNSET if artic is None else [float(x) for x in artic],
        phone=msgspec.UNSET if phone is None else phone,
    )


def to_builtins(msg: Any) -> dict[str, Any]:
    """A message as plain Python (``type``/``op`` key included, bin fields as bytes)."""
    out: dict[str, Any] = msgspec.to_builtins(msg, builtin_types=(bytes,))
    return out
