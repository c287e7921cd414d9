"""fapstream.wire and fapstream.jsonl: decoding untrusted bytes, encoding rules, helpers.

Payloads are built with the independent ``msgpack`` package from the golden
vectors, then broken one way at a time; every break must be a ``DecodeError``
whose text names the field.
"""
from __future__ import annotations

import base64
import json
import math
import struct

import msgpack
import msgspec
import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from fapstream import jsonl, wire
from fapstream.errors import DecodeError

from . import schemacheck

VECTORS = schemacheck.SCHEMAS / "vectors"


def plain(case: str) -> dict:
    return msgpack.unpackb((VECTORS / f"{case}.msgpack").read_bytes())


def pack(obj) -> bytes:
    return msgpack.packb(obj, use_bin_type=True)


FRAME = plain("frame.all-driven")


def broken(**changes) -> bytes:
    obj = dict(FRAME)
    for key, value in changes.items():
        if value is DELETE:
            del obj[key]
        else:
            obj[key] = value
    return pack(obj)


DELETE = object()

# (what is wrong, payload, decoder, regex the error must match)
BAD = [
    ("wrong type", broken(seq="7"), wire.FRAME_DECODER, r"^\$\.seq: Expected `int`, got `str`"),
    ("wrong type in list", broken(tongue=[0.0, "x"]), wire.FRAME_DECODER, r"^\$\.tongue\[1\]"),
    ("missing field", broken(mask=DELETE), wire.FRAME_DECODER, r"^\$\.mask: missing required field"),
    ("missing type tag", broken(type=DELETE), wire.FRAME_DECODER, r"^\$\.type: missing"),
    ("missing v", broken(v=DELETE), wire.FRAME_DECODER, r"^\$\.v: missing"),
    ("v is 2", broken(v=2), wire.FRAME_DECODER, r"^\$\.v: Invalid enum value 2"),
    ("v is 1.0", broken(v=1.0), wire.FRAME_DECODER, r"^\$\.v"),
    ("fap too short", broken(fap=bytes(271)), wire.FRAME_DECODER, r"^\$\.fap: .*length >= 272"),
    ("fap too long", broken(fap=bytes(273)), wire.FRAME_DECODER, r"^\$\.fap: .*length <= 272"),
    ("fap as str", broken(fap="x" * 272), wire.FRAME_DECODER, r"^\$\.fap: Expected `bytes`"),
    ("fap slot 0 set", broken(fap=b"\1" + bytes(271)), wire.FRAME_DECODER, r"^\$\.fap: slots 0-1"),
    ("mask too short", broken(mask=bytes(8)), wire.FRAME_DECODER, r"^\$\.mask: .*length >= 9"),
    ("mask bit 69", broken(mask=bytes(8) + b"\x10"), wire.FRAME_DECODER, r"^\$\.mask: bits 69-72"),
    ("NaN in tongue", broken(tongue=[0.0, math.nan]), wire.FRAME_DECODER,
     r"^\$\.tongue\[1\]: nan is not finite"),
    ("inf in artic", broken(artic=[math.inf]), wire.FRAME_DECODER, r"^\$\.artic\[0\]: inf"),
    ("oversize tongue", broken(tongue=[0.0] * 65), wire.FRAME_DECODER, r"^\$\.tongue: .*length <= 64"),
    ("viseme too short", broken(viseme=[1, 2]), wire.FRAME_DECODER, r"^\$\.viseme: .*length >= 3"),
    ("viseme select 15", broken(viseme=[15, 0, 0]), wire.FRAME_DECODER, r"^\$\.viseme\[0\]: select 15"),
    ("blend 64", broken(viseme=[1, 2, 64]), wire.FRAME_DECODER, r"^\$\.viseme\[2\]: .*<= 63"),
    ("expression select 7", broken(expression=[0, 0, 7, 0]), wire.FRAME_DECODER,
     r"^\$\.expression\[2\]: select 7"),
    ("negative seq", broken(seq=-1), wire.FRAME_DECODER, r"^\$\.seq: Expected `int` >= 0"),
    ("pts beyond int64", broken(pts_ns=2**63), wire.FRAME_DECODER, r"^\$\.pts_ns: .*<= 9223372036854775807"),
    ("wall beyond int64", broken(wall_ns=2**64 - 1), wire.FRAME_DECODER, r"^\$\.wall_ns"),
    ("stream with slash", broken(stream="a/b"), wire.FRAME_DECODER, r"^\$\.stream: .*regex"),
    ("stream with newline", broken(stream="default\n"), wire.FRAME_DECODER, r"^\$\.stream"),
    ("stream too long", broken(stream="x" * 65), wire.FRAME_DECODER, r"^\$\.stream"),
    ("empty stream", broken(stream=""), wire.FRAME_DECODER, r"^\$\.stream"),
    ("phone too long", broken(phone="abcdefghi"), wire.FRAME_DECODER, r"^\$\.phone"),
    ("unknown type tag", broken(type="framez"), wire.DATA_DECODER, r"^\$\.type: Invalid value 'framez'"),
    ("event on frame decoder", pack(plain("end.done")), wire.FRAME_DECODER, r"^\$\.type: Invalid value 'end'"),
    ("frame on event decoder", pack(FRAME), wire.EVENT_DECODER, r"^\$\.type: Invalid value 'frame'"),
    ("truncated", pack(FRAME)[:-3], wire.FRAME_DECODER, r"^\$: not valid msgpack"),
    ("trailing bytes", pack(FRAME) + b"\xc0", wire.FRAME_DECODER, r"^\$: not valid msgpack"),
    ("empty", b"", wire.FRAME_DECODER, r"^\$: not valid msgpack"),
    ("non-map", pack([1, 2, 3]), wire.FRAME_DECODER, r"^\$: Expected `object`, got `array`"),
    ("nil", pack(None), wire.DATA_DECODER, r"^\$: Expected `object`, got `None`"),
    ("non-str keys", pack({1: 2}), wire.FRAME_DECODER, r"^\$: map key: Expected `str`, got `int`"),
    ("over 64 KiB", broken(junk=bytes(70000)), wire.FRAME_DECODER, r"^\$: message of \d+ bytes exceeds"),
    ("deep nesting under an unknown key", b"\x82\xa4type\xa5frame\xa4junk" + b"\x91" * 60000 + b"\xc0",
     wire.FRAME_DECODER, r"^\$: nesting too deep"),
    ("hello duplicate names", pack(dict(plain("hello.default"), tongue_names=["a", "a"])),
     wire.EVENT_DECODER, r"^\$\.tongue_names\[1\]: 'a' appears twice"),
    ("hello NaN fps", pack(dict(plain("hello.default"), fps=math.nan)), wire.EVENT_DECODER, r"^\$\.fps"),
    ("hello wrong clock", pack(dict(plain("hello.default"), clock="wall")), wire.EVENT_DECODER,
     r"^\$\.clock"),
    ("utterance bad segment", pack(dict(plain("utterance.text"), segments=[{"phone": "a"}])),
     wire.EVENT_DECODER, r"^\$\.segments\[0\]\.start_ns: missing required field"),
    ("utterance too many segments",
     pack(dict(plain("utterance.text"), segments=[{"phone": "a", "start_ns": 0, "dur_ns": 1}] * 1001)),
     wire.EVENT_DECODER, r"^\$\.segments: .*length <= 1000"),
    ("utterance bad lang", pack(dict(plain("utterance.text"), lang="Czech")), wire.EVENT_DECODER,
     r"^\$\.lang"),
    ("end bad reason", pack(dict(plain("end.done"), reason="bored")), wire.EVENT_DECODER, r"^\$\.reason"),
    ("audio odd pcm", pack(dict(plain("audio.stereo"), pcm=bytes(6))), wire.AUDIO_DECODER,
     r"^\$\.pcm: 6 bytes is not a whole number of 2-channel"),
    ("audio bad format", pack(dict(plain("audio.mono"), format="f32le")), wire.AUDIO_DECODER,
     r"^\$\.format"),
    ("say rate out of range", pack(dict(plain("say.full"), rate=3.0)), wire.REQUEST_DECODER,
     r"^\$\.rate: .*<= 2\.0"),
    ("say empty text", pack(dict(plain("say.minimal"), text="")), wire.REQUEST_DECODER, r"^\$\.text"),
    ("unknown op", pack({"op": "sing", "v": 1}), wire.REQUEST_DECODER, r"^\$\.op: Invalid value 'sing'"),
    ("request without v", pack({"op": "ping"}), wire.REQUEST_DECODER, r"^\$\.v: missing"),
    ("request over 4 MiB", pack(dict(plain("phonemes.audio"),
                                     audio={"rate": 16000, "channels": 1, "format": "s16le",
                                            "pcm": bytes(4 * 1024 * 1024 + 2)})),
     wire.REQUEST_DECODER, r"^\$: message of \d+ bytes exceeds the 4194304-byte limit"),
]


@pytest.mark.parametrize("what,payload,decoder,match", BAD, ids=[b[0] for b in BAD])
def test_bad_payload_is_a_decode_error_naming_the_field(what, payload, decoder, match):
    with pytest.raises(DecodeError, match=match):
        decoder.decode(payload)


def test_decode_error_is_a_value_error_and_chained():
    with pytest.raises(ValueError) as info:
        wire.FRAME_DECODER.decode(broken(seq="7"))
    assert isinstance(info.value.__cause__, msgspec.ValidationError)


# -- what decoders accept ---------------------------------------------------------------


@given(st.permutations(list(FRAME)))
def test_any_key_order(keys):
    f = wire.FRAME_DECODER.decode(pack({k: FRAME[k] for k in keys}))
    assert wire.Encoder().encode(f) == pack(FRAME)  # re-encoded in the canonical order


def test_float32_accepted_and_reencoded_as_float64():
    payload = msgpack.packb(FRAME, use_single_float=True)
    assert b"\xca" in payload and b"\xcb" not in payload
    f = wire.FRAME_DECODER.decode(payload)
    assert f.tongue == [float(np.float32(x)) for x in FRAME["tongue"]]
    assert b"\xca" not in wire.Encoder().encode(f)
    hello = wire.EVENT_DECODER.decode(msgpack.packb(plain("hello.no-names"), use_single_float=True))
    assert hello.fps == pytest.approx(29.97, rel=1e-6)


def test_ints_accepted_for_floats_but_encoded_as_float64():
    f = wire.FRAME_DECODER.decode(broken(tongue=[0, 1, -1]))
    assert f.tongue == [0.0, 1.0, -1.0] and all(type(x) is float for x in f.tongue)
    hello = wire.Hello(v=1, stream="s", session=1, fps=25, clock="monotonic", lead_ns=0,
                       tongue_names=[], artic_names=[], pts_ns=0, wall_ns=0)
    assert msgpack.unpackb(wire.Encoder().encode(hello))["fps"] == 25.0
    assert b"\xa3fps\xcb" in wire.Encoder().encode(hello)
    say = wire.Say(v=1, text="a", lang="cs", rate=1)
    assert b"\xa4rate\xcb" in wire.Encoder().encode(say)


@pytest.mark.parametrize("tongue, artic, error", [
    ([0.0, 1.0], [0.0, math.nan], r"^\$\.artic\[1\]: nan is not finite$"),
    ([math.inf, 0.0], [0.0], r"^\$\.tongue\[0\]: inf is not finite$"),
    ([0.0, 0.5], [-math.inf, math.inf], r"^\$\.artic\[0\]: -inf is not finite$"),  # sum NaN
    ([math.inf, -math.inf], DELETE, r"^\$\.tongue\[0\]: inf is not finite$"),
    ([1e308, 1e308], [1e308, -1e308], None),    # finite values whose sum overflows: valid
    ([-1.5, 2], [0, 3.25], None),               # ints decode as floats
])
def test_frame_float_checks_over_both_lists(tongue, artic, error):
    # Frame.__post_init__ tests tongue + artic in one pass; the details must stay per field
    data = broken(tongue=tongue, artic=artic)
    if error is not None:
        with pytest.raises(DecodeError, match=error):
            wire.FRAME_DECODER.decode(data)
        return
    f = wire.FRAME_DECODER.decode(data)
    assert f.tongue == [float(x) for x in tongue] and all(type(x) is float for x in f.tongue)
    assert f.artic == ([] if artic is DELETE else [float(x) for x in artic])
    assert all(type(x) is float for x in f.artic)


def test_built_frame_floats_coerced_or_refused():
    base = dict(v=1, stream="s", utt=0, seq=0, t_ns=0, pts_ns=0, wall_ns=0, fap=bytes(272),
                mask=bytes(9), viseme=[0, 0, 0], expression=[0, 0, 0, 0])
    # ints, bools and float subclasses (numpy) become exact floats, so they encode as float64
    f = wire.Frame(**base, tongue=[1.0, 2], artic=[np.float64(0.5), True])
    assert [type(x) for x in f.tongue + f.artic] == [float] * 4
    assert f.tongue == [1.0, 2.0] and f.artic == [0.5, 1.0]
    back = msgpack.unpackb(wire.Encoder().encode(f))
    assert back["tongue"] == [1.0, 2.0] and back["artic"] == [0.5, 1.0]
    assert wire.Encoder().encode(f).count(b"\xcb") == 4
    g = wire.Frame(**base, tongue=[np.float64(0.25)])  # artic unset
    assert type(g.tongue[0]) is float and g.artic is msgspec.UNSET
    with pytest.raises(ValueError, match=r"^\$\.artic\[1\]: inf is not finite$"):
        wire.Frame(**base, tongue=[0], artic=[0.0, np.float64("inf")])
    with pytest.raises(ValueError):
        wire.Frame(**base, tongue=[0.0, "x"])


def test_unknown_keys_ignored():
    for case, decoder in (("frame.lips", wire.FRAME_DECODER), ("hello.default", wire.EVENT_DECODER),
                          ("audio.mono", wire.AUDIO_DECODER), ("say.full", wire.REQUEST_DECODER)):
        obj = plain(case)
        extended = {**obj, "future_field": {"nested": [1, 2.5, b"x"]}, "zz": None}
        assert decoder.decode(pack(extended)) == decoder.decode(pack(obj))


def test_optional_fields_absent_on_the_wire():
    f = wire.make_frame(stream="s", utt=0, seq=0, t_ns=0, pts_ns=0, wall_ns=0)
    keys = list(msgpack.unpackb(wire.Encoder().encode(f)))
    assert keys == ["type", "v", "stream", "utt", "seq", "t_ns", "pts_ns", "wall_ns", "fap", "mask",
                    "viseme", "expression", "tongue"]
    f = wire.make_frame(stream="s", utt=0, seq=0, t_ns=0, pts_ns=0, wall_ns=0, artic=[0.5], phone="a")
    assert list(msgpack.unpackb(wire.Encoder().encode(f)))[-2:] == ["artic", "phone"]


# -- encoding rules and the fap/mask layout -------------------------------------------


def test_mask_bit_layout_worked_example():
    # docs/protocol.md: FAPs 1 (viseme valid), 3, 8, 9 and 68 driven.
    mask = wire.pack_mask([1, 3, 8, 9, 68])
    assert mask.hex() == "850100000000000008"
    assert list(np.flatnonzero(wire.unpack_mask(mask)) + 1) == [1, 3, 8, 9, 68]


def test_fap_layout_worked_example():
    fap = wire.pack_fap({3: 300, 5: -2})
    assert len(fap) == 272
    assert fap[8:12] == struct.pack("<i", 300) == bytes.fromhex("2c010000")
    assert fap[16:20] == struct.pack("<i", -2) == bytes.fromhex("feffffff")


def test_encoder_refuses_oversize_data_message():
    segs = [wire.Segment("a" * 8, 2**62 + i, 2**62) for i in range(1000)]
    big = wire.UtteranceMsg(v=1, stream="s", utt=0, lang="cs", text="ž" * 8192, segments=segs,
                            start_pts_ns=0)
    with pytest.raises(ValueError, match=r"UtteranceMsg of \d+ bytes exceeds the 65536-byte limit"):
        wire.Encoder().encode(big)
    buf = bytearray()
    with pytest.raises(ValueError, match="65536"):
        wire.Encoder().encode_into(big, buf)


def test_make_frame_and_pack_helpers_validate():
    with pytest.raises(ValueError, match="FAP 2: only low-level"):
        wire.pack_fap({2: 1})
    with pytest.raises(ValueError, match="does not fit int32"):
        wire.pack_fap({3: 2**31})
    with pytest.raises(ValueError, match="outside 1..68"):
        wire.pack_mask([69])
    with pytest.raises(ValueError, match=r"\$\.tongue\[0\]: nan"):
        wire.make_frame(stream="s", utt=0, seq=0, t_ns=0, pts_ns=0, wall_ns=0, tongue=[math.nan])
    f = wire.make_frame(stream="s", utt=0, seq=0, t_ns=0, pts_ns=0, wall_ns=0, fap={3: 5},
                        viseme=(1, 2, 3))
    assert list(np.flatnonzero(f.driven()) + 1) == [1, 3]


def test_topics_and_subscription():
    assert wire.topic("default", "frame") == b"default/frame"
    assert wire.subscription("default") == b"default/"
    assert wire.split_topic(b"a.b-c_9/audio") == ("a.b-c_9", "audio")
    for bad in (b"default", b"default/frames", b"/frame", b"a/b/frame", b"\xff/frame",
                b"default\n/frame"):
        with pytest.raises(DecodeError, match="topic"):
            wire.split_topic(bad)
    with pytest.raises(ValueError, match="stream name"):
        wire.topic("a b", "frame")
    assert wire.decoder_for_topic(b"s/event") is wire.EVENT_DECODER
    assert wire.channel_of(wire.EVENT_DECODER.decode(pack(plain("end.done")))) == "event"


def test_decode_reply():
    assert wire.decode_reply("ping", pack({"ok": True, "wall_ns": -5})) == wire.OkPing(True, -5)
    err = wire.decode_reply("status", pack({"ok": False, "error": "busy"}))
    assert err == wire.ErrorReply(False, "busy")
    with pytest.raises(DecodeError, match=r"^\$\.start_pts_ns: missing"):
        wire.decode_reply("say", pack({"ok": True, "utt": 1}))
    with pytest.raises(DecodeError, match=r"^\$\.ok: missing"):
        wire.decode_reply("say", pack({"utt": 1}))
    with pytest.raises(ValueError, match="unknown op"):
        wire.decode_reply("sing", pack({"ok": True}))


# -- round trips (Hypothesis) -----------------------------------------------------------

u64 = st.integers(0, 2**64 - 1)
nanos = st.integers(0, 2**63 - 1)
finite = st.floats(allow_nan=False, allow_infinity=False)
frames = st.builds(
    wire.make_frame,
    stream=st.from_regex(r"\A[A-Za-z0-9_.-]{1,64}\Z"), utt=u64, seq=u64, t_ns=nanos, pts_ns=nanos,
    wall_ns=st.integers(-(2**63), 2**63 - 1),
    fap=st.dictionaries(st.integers(3, 68), st.integers(-(2**31), 2**31 - 1)),
    viseme=st.none() | st.tuples(st.integers(0, 14), st.integers(0, 14), st.integers(0, 63)),
    expression=st.none() | st.tuples(st.integers(0, 6), st.integers(0, 63), st.integers(0, 6),
                                     st.integers(0, 63)),
    tongue=st.lists(finite, max_size=6), artic=st.none() | st.lists(finite, max_size=12),
    phone=st.none() | st.text(st.characters(blacklist_categories=("Cs",)), min_size=1, max_size=8))


@given(frames)
def test_frame_round_trip(f):
    data = wire.Encoder().encode(f)
    assert wire.FRAME_DECODER.decode(data) == f
    obj = msgpack.unpackb(data)
    assert obj == wire.to_builtins(f)
    assert msgpack.packb(obj) == data
    assert not schemacheck.errors("frame", obj)


@given(frames)
def test_jsonl_round_trip(f):
    tn = [f"t{i}" for i in range(len(f.tongue))]
    an = [f"a{i}" for i in range(len(f.artic))] if f.artic is not msgspec.UNSET else []
    obj = jsonl.to_json(f, tongue_names=tn, artic_names=an)
    line = jsonl.dumps(obj)
    assert "\n" not in line
    back = jsonl.from_json(jsonl.loads(line), tongue_names=tn, artic_names=an)
    assert back == f


# -- jsonl ------------------------------------------------------------------------------


def test_jsonl_frame_object():
    f = wire.FRAME_DECODER.decode((VECTORS / "frame.lips.msgpack").read_bytes())
    names = ["tb", "tt", "tw", "tg", "ta", "tc"]
    obj = jsonl.to_json(f, tongue_names=names)
    assert list(obj) == ["type", "v", "stream", "utt", "seq", "t_ns", "pts_ns", "wall_ns", "fap",
                         "viseme", "expression", "tongue", "phone"]
    assert len(obj["fap"]) == 68 and obj["fap"][:2] == [None, None]
    assert {i + 1: v for i, v in enumerate(obj["fap"]) if v is not None} == \
        {3: 412, 4: -35, 5: -120, 6: 18, 7: 18, 16: 60, 17: 60}
    assert obj["viseme"] == [4, 9, 40] and obj["expression"] is None
    assert obj["tongue"] == dict(zip(names, f.tongue))
    json.loads(jsonl.dumps(obj))  # plain JSON
    with pytest.raises(ValueError, match="6 tongue values but 0 tongue_names"):
        jsonl.to_json(f)


def test_jsonl_undriven_nonzero_slot_is_null():
    # Undriven means "not controlled": a value in an undriven slot is not shown.
    fap = wire.pack_fap({3: 7, 4: 9})
    f = wire.Frame(v=1, stream="s", utt=0, seq=0, t_ns=0, pts_ns=0, wall_ns=0, fap=fap,
                   mask=wire.pack_mask([3]), viseme=[0, 0, 0], expression=[0, 0, 0, 0], tongue=[])
    assert jsonl.to_json(f)["fap"][2:4] == [7, None]


def test_jsonl_other_messages():
    audio = wire.AUDIO_DECODER.decode((VECTORS / "audio.stereo.msgpack").read_bytes())
    obj = jsonl.to_json(audio)
    assert base64.b64decode(obj["pcm"], validate=True) == audio.pcm
    assert jsonl.from_json(obj) == audio
    utt = wire.EVENT_DECODER.decode((VECTORS / "utterance.text-nil.msgpack").read_bytes())
    obj = jsonl.to_json(utt)
    assert obj["text"] is None and obj["segments"][0] == {"phone": "HH", "start_ns": 0,
                                                          "dur_ns": 80_000_000}
    req = wire.REQUEST_DECODER.decode((VECTORS / "phonemes.audio.msgpack").read_bytes())
    obj = jsonl.to_json(req)
    assert list(obj)[:2] == ["op", "v"] and isinstance(obj["audio"]["pcm"], str)
    assert jsonl.from_json(obj) == req
    status = wire.OkStatus(ok=True, state="idle", utt=None, queue=[], dropped=0)
    assert jsonl.dumps(status) == '{"ok":true,"state":"idle","utt":null,"queue":[],"dropped":0}'
    with pytest.raises(DecodeError, match="neither 'type' nor 'op'"):
        jsonl.from_json({"ok": True})
    with pytest.raises(DecodeError, match=r"\$\.fap"):
        jsonl.from_json({**jsonl.to_json(wire.make_frame(stream="s", utt=0, seq=0, t_ns=0,
                                                         pts_ns=0, wall_ns=0)), "fap": [1] * 68})
    with pytest.raises(DecodeError, match="not a JSON line"):
        jsonl.loads("{")
    with pytest.raises(TypeError):
        jsonl.to_json({"type": "frame"})
