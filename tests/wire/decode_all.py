"""Decode untrusted bytes every way a peer could: shared by the Hypothesis fuzz tests
(test_fuzz.py) and the atheris harness (run as a script, so no test-only imports here)."""
from __future__ import annotations

from fapstream import wire
from fapstream.errors import DecodeError

DECODERS = [wire.FRAME_DECODER, wire.EVENT_DECODER, wire.AUDIO_DECODER, wire.DATA_DECODER,
            wire.REQUEST_DECODER]
ENCODER = wire.Encoder()


def check(data: bytes) -> int:
    """Decode *data* every way; return how many decoders accepted it."""
    accepted = 0
    for decoder in DECODERS:
        try:
            msg = decoder.decode(data)
        except DecodeError:
            continue
        accepted += 1
        assert decoder.decode(ENCODER.encode(msg)) == msg
    for op in wire.REPLY_TYPES:
        try:
            wire.decode_reply(op, data)
        except DecodeError:
            pass
    try:
        wire.split_topic(data)
    except DecodeError:
        pass
    return accepted
