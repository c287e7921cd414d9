"""The producer's behaviour hooks, live on a manual clock: bml/behave ops, feedback in order at the
right pts, speech-less blocks laid over speech, REPLACE, idle frames between utterances."""
from __future__ import annotations

import msgspec
import numpy as np
import pytest

from fapstream.behaviour.bml import BML_NS
from tests.helpers import ProducerRig
from fapstream.wire import (REQUEST_DECODER, Behave, BehaveSpeech, BmlReq, Encoder, End, ErrorReply, Feedback,
                            Frame, Hello, OkBehave, SpeechPart, decode_reply)

NOD = (f'<bml xmlns="{BML_NS}" id="bml1"><speech id="s1"><text>Dobrý den, vítám vás na '
       '<sync id="stress"/>nádraží.</text></speech><head id="nod1" lexeme="NOD" repetition="2" '
       'stroke="s1:stress"/><faceLexeme id="brows1" lexeme="RAISE_BROWS" start="s1:stress-0.2" '
       'end="nod1:end"/></bml>')


class Rig(ProducerRig):
    """The shared rig with this file's producer settings (seed 3) and a request helper."""

    def __init__(self, port: int, *, idle: bool, fps: float = 25):
        super().__init__(port, fps=fps, idle=idle, seed=3)
        self.enc = Encoder()

    def request(self, req):
        data = self.p.handle(self.enc.encode(req))
        return decode_reply(type(req).__struct_config__.tag, data)

    def of(self, kind):
        return self.messages(kind)


@pytest.fixture
def rig(port):
    r = Rig(port, idle=False)
    yield r
    r.close()


@pytest.fixture
def idle_rig(port):
    r = Rig(port, idle=True)
    yield r
    r.close()


def test_bml_op_feedback_in_order_and_on_time(rig):
    reply = rig.request(BmlReq(v=1, bml=NOD))
    assert isinstance(reply, OkBehave) and reply.utt >= 1
    rig.run_until(rig.clock.now_ns + 5 * 10**9)
    fb = rig.of(Feedback)
    assert fb[0].id == "bml1:start" and fb[-1].id == "bml1:end"
    assert [m.pts_ns for m in fb] == sorted(m.pts_ns for m in fb)
    assert all(m.pts_ns == reply.start_pts_ns + m.t_ns and m.utt == reply.utt for m in fb)
    # each feedback goes out before any frame later than it (both lead their pts by lead_ns)
    last_frame = -1
    for m in rig.messages():
        if isinstance(m, Frame):
            last_frame = m.pts_ns
        elif isinstance(m, Feedback):
            assert m.pts_ns >= last_frame
    frames = [f for f in rig.of(Frame) if f.utt == reply.utt]
    pitch = np.array([f.fap_values()[47] for f in frames], dtype=float)
    peaks = sum(1 for k in range(1, len(pitch) - 1) if pitch[k] > 0.2 * pitch.max() and pitch[k] >= pitch[k - 1]
                and pitch[k] > pitch[k + 1])
    assert peaks == 2
    stroke = next(m for m in fb if m.id == "bml1:nod1:stroke")
    first_peak = next(f for k, f in enumerate(frames[1:-1], 1)
                      if pitch[k] >= pitch[k - 1] and pitch[k] > pitch[k + 1])
    assert abs(first_peak.pts_ns - stroke.pts_ns) <= 40_000_000
    assert max(f.fap_values()[30] for f in frames) > 50
    assert any(isinstance(m, End) and m.utt == reply.utt for m in rig.messages())


def test_behave_op_and_a_speechless_merge_over_speech(rig):
    say = rig.request(Behave(v=1, id="b1", behaviours=[], speech=BehaveSpeech(
        id="s1", parts=[SpeechPart(text="Máma má pivo a Bob má mapu, ale pomoc nepřišla.")])))
    assert say.utt >= 1
    rig.run_until(rig.clock.now_ns + 500_000_000)
    over = rig.request(Behave(v=1, id="b2", behaviours=[{"element": "faceLexeme", "id": "f", "lexeme": "RAISE_BROWS",
                                                         "start": "0", "end": "1"},
                                                        {"element": "gesture", "id": "g"}]))
    assert over.utt == 0 and over.warnings and "gesture" in over.warnings[0]
    rig.run_until(rig.clock.now_ns + 4 * 10**9)
    frames = [f for f in rig.of(Frame) if f.utt == say.utt]
    inside = [f for f in frames if over.start_pts_ns + 300_000_000 <= f.pts_ns <= over.start_pts_ns + 700_000_000]
    assert inside and min(f.fap_values()[30] for f in inside) > 50   # brows up on the speech frames
    fb = [m for m in rig.of(Feedback) if m.bml == "b2"]
    assert fb[0].kind == "warningFeedback" and fb[-1].id == "b2:end"
    assert fb[-1].pts_ns == over.start_pts_ns + 1_000_000_000


def test_replace_interrupts(rig):
    a = rig.request(BmlReq(v=1, bml=NOD))
    rig.run_until(rig.clock.now_ns + 300_000_000)
    b = rig.request(BmlReq(v=1, bml=NOD.replace('id="bml1"', 'id="bml2" composition="REPLACE"')))
    rig.run_until(rig.clock.now_ns + 6 * 10**9)
    ends = {m.utt: m.reason for m in rig.of(End)}
    assert ends[a.utt] == "cancelled" and ends[b.utt] == "done"


def test_bad_bml_is_an_error_reply(rig):
    r = rig.request(BmlReq(v=1, bml="<bml"))
    assert isinstance(r, ErrorReply) and "malformed XML" in r.error and "\n" not in r.error
    cyc = f'<bml xmlns="{BML_NS}" id="b"><head id="h" lexeme="NOD" start="h:end"/></bml>'
    r = rig.request(BmlReq(v=1, bml=cyc))
    assert isinstance(r, ErrorReply) and "cyclic sync references: h -> h" in r.error


def test_idle_frames_flow_between_utterances(idle_rig):
    r = idle_rig
    r.run_until(r.clock.now_ns + 3 * 10**9)
    idle = [f for f in r.of(Frame) if f.utt == 0]
    assert len(idle) >= 60   # 25 fps for ~3 s, a living face for a subscriber that joins now
    hello = r.of(Hello)[0]
    assert "idle" in hello.caps and "bml" in hello.caps
    say = r.p.say("Máma má pivo.", "cs")
    r.run_until(r.clock.now_ns + 4 * 10**9)
    frames = r.of(Frame)
    pts = [f.pts_ns for f in frames]
    assert pts == sorted(pts) and len(set(pts)) == len(pts)       # idle and speech never overlap
    seqs = [f.seq for f in frames]
    assert seqs == list(range(seqs[0], seqs[0] + len(seqs)))
    after = [f for f in frames if f.utt == 0 and f.pts_ns > say.start_pts_ns]
    assert after, "idle frames resume after the utterance"
    moving = np.array([f.fap_values()[[18, 22, 47, 48]] for f in idle])
    assert np.abs(moving).max() > 0   # eyes and head alive


def test_requests_decode_with_the_independent_client():
    import msgpack
    data = Encoder().encode(Behave(v=1, id="b", behaviours=[{"element": "head", "id": "h", "lexeme": "NOD"}]))
    obj = msgpack.unpackb(data)
    assert obj["op"] == "behave" and obj["behaviours"][0]["lexeme"] == "NOD"
    assert REQUEST_DECODER.decode(msgpack.packb(obj)) == msgspec.msgpack.decode(data, type=Behave)
