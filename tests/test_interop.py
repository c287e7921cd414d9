"""What two independent clients (Node.js, C++) ran into (issue 19): requests decoded liberally,
BCP-47 language tags, `status` during a cancel, the last frame's phone, nothing after `end`."""
from __future__ import annotations

import json

import msgpack
import msgspec
import pytest

from fapstream import wire
from fapstream.phones import language
from fapstream.wire import End, Frame, UtteranceMsg

from tests.helpers import ProducerRig


def request(**fields) -> bytes:
    return msgpack.packb(fields, use_bin_type=True)


def test_whole_number_floats_are_accepted_where_integers_are_expected():
    say = wire.REQUEST_DECODER.decode(request(op="say", v=1.0, text="Ahoj", lang="cs", rate=1))
    assert say.v == 1 and say.rate == 1.0 and type(say.rate) is float
    assert wire.REQUEST_DECODER.decode(request(op="cancel", v=1, utt=7.0)).utt == 7
    seg = wire.REQUEST_DECODER.decode(request(op="phonemes", v=1.0, lang="cs",
                                              segments=[{"phone": "a", "start_ns": 0.0, "dur_ns": 1e8}]))
    assert seg.segments[0].dur_ns == 100_000_000 and type(seg.segments[0].start_ns) is int


@pytest.mark.parametrize("fields, error", [
    ({"op": "say", "v": 1.5, "text": "a", "lang": "cs"}, "$.v: Expected `int`, got `float`"),
    ({"op": "ping", "v": True}, "$.v: Expected `int`, got `bool`"),
    ({"op": "cancel", "v": 1, "utt": "3"}, "$.utt: Expected `int`, got `str`"),
    ({"op": "cancel", "v": 1, "utt": 2.0**64}, "$.utt"),
])
def test_the_rest_stays_strict(fields, error):
    with pytest.raises(wire.DecodeError) as e:
        wire.REQUEST_DECODER.decode(request(**fields))
    assert str(e.value).startswith(error)


@pytest.mark.parametrize("tag, lang", [("cs", "cs"), ("en-US", "en"), ("en-GB", "en"), ("cs-CZ", "cs"),
                                       ("EN", "en"), ("ces", "cs"), ("eng", "en"), ("en_US", "en")])
def test_bcp47_tags_are_read_by_their_language_subtag(tag, lang):
    assert language(tag) == lang


def test_unsupported_language_is_named():
    with pytest.raises(ValueError, match=r"unsupported language 'de-AT' \(supported: cs, en"):
        language("de-AT")


def test_producer_speaks_en_us_as_english_and_says_so(port):
    r = ProducerRig(port)
    try:
        reply = msgspec.msgpack.decode(r.p.handle(request(op="say", v=1.0, text="hello", lang="en-US")))
        assert reply["ok"] is True, reply
        bad = msgspec.msgpack.decode(r.p.handle(request(op="say", v=1, text="hallo", lang="de")))
        assert bad == {"ok": False, "error": bad["error"]} and "unsupported language 'de'" in bad["error"]
        r.run_until(r.clock() + 3 * 10**9)
        assert [u.lang for u in r.messages(UtteranceMsg)] == ["en"]
    finally:
        r.close()


def test_status_during_a_cancel_still_names_the_utterance_until_its_end(port):
    r = ProducerRig(port)
    try:
        t0 = r.clock()
        ok = r.p.say("Dobrý den, já jsem mluvící hlava a umím česky.")
        r.run_until(t0 + 600_000_000)
        assert r.p.cancel().utt == ok.utt
        during = r.p.status()
        assert (during.state, during.utt) == ("speaking", ok.utt)     # the ramp is still to be sent
        r.run_until(t0 + 3 * 10**9)
        after = r.p.status()
        assert (after.state, after.utt) == ("idle", None)
        assert r.messages(End)[0].reason == "cancelled"
    finally:
        r.close()


def test_last_frame_has_no_phone_and_no_frame_follows_end(port):
    r = ProducerRig(port)
    try:
        ok = r.p.say("Ahoj")
        r.run_until(r.clock() + 3 * 10**9)
        order = [m for m in r.messages() if isinstance(m, (Frame, End)) and m.utt == ok.utt]
        assert isinstance(order[-1], End) and order[-1].reason == "done"
        frames = order[:-1]
        assert frames[-1].phone is msgspec.UNSET and all(isinstance(f.phone, str) for f in frames[:-1])
        assert max(f.pts_ns for f in frames) < order[-1].pts_ns
    finally:
        r.close()


def test_say_schema_and_doc_agree_on_interrupt_and_languages():
    from pathlib import Path

    repo = Path(__file__).resolve().parents[1]
    say = json.loads((repo / "schemas" / "say.json").read_text(encoding="utf-8"))["properties"]
    assert "front of the queue" in say["interrupt"]["description"]
    assert "instead of queueing" not in say["interrupt"]["description"]
    assert "cs and en" in say["lang"]["description"] and "en-US" in say["lang"]["examples"]
    doc = (repo / "docs" / "protocol.md").read_text(encoding="utf-8")
    assert "puts this one at the **front** of\n  the queue" in doc
    assert "speaks `cs` (Czech) and `en` (English)" in doc
