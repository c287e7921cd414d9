"""The Producer on a manual clock: pacing, heartbeats, queue, cancel ramp, audio, bad requests."""
from __future__ import annotations

import msgpack
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from fapstream.producer import CANCEL_RAMP_NS, HEARTBEAT_NS, HELLO_NS, Producer
from fapstream.synth import synthesize
from fapstream.transport import Subscriber
from fapstream.wire import (
    MAX_CONTROL_REQUEST,
    MAX_DATA_MESSAGE,
    Audio,
    End,
    Frame,
    Heartbeat,
    Hello,
    Segment,
    UtteranceMsg,
)
from tests.helpers import ManualClock, ProducerRig, tone


@pytest.fixture
def rig(port):
    r = ProducerRig(port)
    yield r
    r.close()


def test_pacing_is_absolute_and_lead_ahead_despite_late_wakeups(port):
    r = ProducerRig(port, fps=60)
    try:
        t0 = r.clock()
        ok = r.p.say("ahoj světe")
        assert ok.utt == 1 and ok.start_pts_ns == t0 + r.p.lead_ns
        r.run_until(t0 + 3 * 10**9, jitter_ns=7_000_000, rng=np.random.default_rng(5))
        frames = [(t, m) for t, m in r.log if isinstance(m, Frame)]
        period = r.p.frame_period_ns
        anim = synthesize("ahoj světe", fps=60)
        assert len(frames) == len(anim.frames)
        for k, (sent, f) in enumerate(frames):
            assert f.pts_ns == ok.start_pts_ns + anim.frames[k].t_ns        # exact, no drift
            assert f.seq == k and f.utt == 1 and f.wall_ns == 42
            assert f.fap == anim.frames[k].fap
            # sent lead_ns ahead, late by at most one wake-up, never early
            assert 0 <= sent - (f.pts_ns - r.p.lead_ns) < 7_000_000 + period
        end = r.messages(End)[0]
        assert end.reason == "done"
        assert end.pts_ns == ok.start_pts_ns + max(anim.utterance.duration_ns, anim.frames[-1].t_ns + period)
    finally:
        r.close()


def test_heartbeat_every_250ms_and_hello_every_second_at_all_times(rig):
    t0 = rig.clock()
    rig.run_until(t0 + 500_000_000)
    rig.p.say("aaaa")
    rig.run_until(t0 + 3 * 10**9)
    beats = [m.pts_ns - t0 for m in rig.messages(Heartbeat)]
    assert beats == [HEARTBEAT_NS * k for k in range(1, 13)]
    hellos = rig.messages(Hello)
    assert [h.pts_ns - t0 for h in hellos] == [HELLO_NS * k for k in range(3)] + [3 * HELLO_NS]
    h = hellos[0]
    assert (h.fps, h.lead_ns, h.clock, h.session) == (25.0, 100_000_000, "monotonic", rig.p.session)
    assert len(h.tongue_names) == 6 and "jaw" in h.artic_names


def test_queue_seq_continuity_and_status(rig):
    t0 = rig.clock()
    a = rig.p.say("máma")
    b = rig.p.say("táta")
    st_ = rig.p.status()
    assert (st_.state, st_.utt, st_.queue, st_.dropped) == ("speaking", a.utt, [b.utt], 0)
    anim = synthesize("máma", fps=25)
    dur = max(anim.utterance.duration_ns, anim.frames[-1].t_ns + rig.p.frame_period_ns)
    assert b.start_pts_ns == a.start_pts_ns + dur              # estimate: right after the first
    rig.run_until(t0 + 4 * 10**9)
    utts = rig.messages(UtteranceMsg)
    assert [u.utt for u in utts] == [a.utt, b.utt] and utts[1].start_pts_ns == b.start_pts_ns
    assert utts[0].text == "máma" and tuple(utts[0].segments) == anim.utterance.segments
    frames = rig.messages(Frame)
    assert [f.seq for f in frames] == list(range(len(frames)))      # continuous across utterances
    assert [e.reason for e in rig.messages(End)] == ["done", "done"]
    assert rig.p.status().state == "idle" and rig.p.status().utt is None


def test_cancel_ramps_to_rest_within_150ms_then_end_cancelled(rig):
    import msgspec

    t0 = rig.clock()
    ok = rig.p.say("Dobrý den, já jsem mluvící hlava a umím česky.")
    rig.run_until(t0 + 600_000_000)
    n_before = len(rig.messages(Frame))
    assert rig.p.cancel().utt == ok.utt
    rig.run_until(t0 + 3 * 10**9)
    frames = rig.messages(Frame)
    end = rig.messages(End)[0]
    assert end.reason == "cancelled" and end.utt == ok.utt
    last, ramp = frames[n_before - 1], frames[n_before:]
    assert ramp and all(f.phone is msgspec.UNSET for f in ramp)      # ramp frames name no phone
    assert ramp[-1].t_ns - last.t_ns <= CANCEL_RAMP_NS               # <= 150 ms of media time
    rest = ramp[-1]
    assert not rest.fap_values().any() and not any(rest.tongue) and not any(rest.artic)
    assert (rest.driven()[2:] == last.driven()[2:]).all()              # driven, at rest
    mags = [np.abs(f.fap_values()).sum() for f in [last, *ramp]]
    assert all(x >= y for x, y in zip(mags, mags[1:])) and mags[0] > 0  # monotone toward rest
    assert [f.seq for f in frames] == list(range(len(frames)))
    assert end.pts_ns == rest.pts_ns + rig.p.frame_period_ns
    full = synthesize("Dobrý den, já jsem mluvící hlava a umím česky.", fps=25)
    assert len(frames) < len(full.frames) // 2                         # the rest was not sent


def test_cancel_before_any_frame_and_cancel_queued(rig):
    ok1 = rig.p.say("ahoj")
    ok2 = rig.p.say("nazdar")
    assert rig.p.cancel(ok2.utt).utt == ok2.utt          # queued: removed, end sent
    assert rig.p.cancel(999).utt is None
    assert rig.p.cancel().utt == ok1.utt                  # current, nothing shown yet
    rig.run_until(rig.clock() + 10**9)
    ends = rig.messages(End)
    assert [(e.utt, e.reason) for e in ends] == [(ok2.utt, "cancelled"), (ok1.utt, "cancelled")]
    assert rig.p.status().state == "idle"


def test_interrupt_cancels_current_and_goes_first(rig):
    t0 = rig.clock()
    a = rig.p.say("Dobrý den, já jsem mluvící hlava.")
    b = rig.p.say("ahoj")
    rig.run_until(t0 + 400_000_000)
    c = rig.p.say("pozor", interrupt=True)
    assert rig.p.status().queue == [c.utt, b.utt]
    rig.run_until(t0 + 5 * 10**9)
    assert [(e.utt, e.reason) for e in rig.messages(End)] == [(a.utt, "cancelled"), (c.utt, "done"),
                                                               (b.utt, "done")]


def test_audio_chunks_are_small_in_sync_and_complete(rig):
    clip = tone(700_000_000, rate=48000, channels=2)
    segs = [Segment(phone="a", start_ns=0, dur_ns=350_000_000),
            Segment(phone="m", start_ns=350_000_000, dur_ns=350_000_000)]
    ok = rig.p.phonemes(segs, "cs", audio=clip)
    rig.run_until(rig.clock() + 2 * 10**9)
    audio = rig.messages(Audio)
    assert b"".join(a.pcm for a in audio) == clip.pcm()
    from fapstream.wire import Encoder
    enc = Encoder()
    assert all(len(enc.encode(a)) <= MAX_DATA_MESSAGE for a in audio)
    assert [a.seq for a in audio] == list(range(len(audio)))
    for a in audio:
        assert a.pts_ns == ok.start_pts_ns + a.t_ns and (a.rate, a.channels) == (48000, 2)
    utt = rig.messages(UtteranceMsg)[0]
    assert utt.text is None and utt.segments == segs


def _req(**kw):
    return msgpack.packb({"v": 1, **kw})


BAD_REQUESTS = [
    (b"", "msgpack"), (b"\xc1", "msgpack"), (msgpack.packb([1, 2]), ""),
    (_req(op="dance"), "op"), (msgpack.packb({"op": "ping", "v": 2}), "v"),
    (_req(op="say"), "text"), (_req(op="say", text="", lang="cs"), "text"),
    (_req(op="say", text="ahoj", lang="cs", rate=9.0), "rate"),
    (_req(op="phonemes", lang="cs", segments=[]), "segments"),
    (_req(op="phonemes", lang="cs", segments=[{"phone": "a", "start_ns": -1, "dur_ns": 1}]), "start_ns"),
    (_req(op="cancel", utt="x"), "utt"),
    (_req(op="say", text="x" * (MAX_CONTROL_REQUEST + 10), lang="cs"), "exceeds"),
]


@pytest.mark.parametrize("data,field", BAD_REQUESTS)
def test_bad_requests_get_one_line_errors(rig, data, field):
    reply = msgpack.unpackb(rig.p.handle(data))
    assert reply["ok"] is False and field in reply["error"] and "\n" not in reply["error"]
    assert msgpack.unpackb(rig.p.handle(_req(op="ping")))["ok"] is True   # still serving


def test_a_failing_synthesis_is_an_error_reply(rig):
    reply = msgpack.unpackb(rig.p.handle(_req(op="say", text="   ", lang="cs")))
    assert reply == {"ok": False, "error": "no words in '   '"}


def test_an_utterance_subscribers_would_refuse_is_refused_up_front(rig):
    segs = [{"phone": "a", "start_ns": i * 10**6, "dur_ns": 10**6} for i in range(1000)]
    ok = msgpack.unpackb(rig.p.handle(_req(op="phonemes", lang="cs", segments=segs)))
    assert ok["ok"] is True                                   # 1000 segments: the limit
    text = "Dobrý den. " * 700                                # more than 1000 segments
    reply = msgpack.unpackb(rig.p.handle(_req(op="say", text=text[:8192], lang="cs")))
    assert reply["ok"] is False and "split the text" in reply["error"]   # before synthesis (issue 14)
    assert rig.p.status().queue == []                         # the first one plays, nothing queued


@pytest.fixture(scope="module")
def lone_producer():
    p = Producer("tcp://127.0.0.1:0", None, synthesize=synthesize, clock=ManualClock())
    yield p
    p.close()


@settings(max_examples=200)
@given(data=st.binary(max_size=300) | st.builds(msgpack.packb, st.dictionaries(
    st.sampled_from(["op", "v", "text", "lang", "utt", "segments", "rate", "interrupt"]),
    st.one_of(st.none(), st.booleans(), st.integers(-2**63, 2**64 - 1), st.floats(),
              st.text(max_size=5), st.lists(st.integers(-2**63, 2**63 - 1), max_size=3)))))
def test_no_request_kills_the_service(lone_producer, data):
    reply = msgpack.unpackb(lone_producer.handle(data))
    assert isinstance(reply, dict) and isinstance(reply["ok"], bool)
    if not reply["ok"]:
        assert reply["error"] and "\n" not in reply["error"]


def test_control_socket_round_trip_and_oversize(port):
    from fapstream.client import Client, ServiceError

    clock = ManualClock()
    p = Producer(f"tcp://127.0.0.1:{port}", "tcp://127.0.0.1:0", synthesize=synthesize, clock=clock,
                 sleep=clock.sleep)
    try:
        import threading
        t = threading.Thread(target=p.run, kwargs={"until_ns": None}, daemon=True)
        t.start()
        with Client(p.ctl_endpoint, timeout_ms=5000) as c:
            assert c.ping().ok
            ok = c.say("ahoj")
            assert ok.utt == 1
            assert c.status().utt in (1, None)
            assert c.phonemes([{"phone": "a", "start_ns": 0, "dur_ns": 10**8}], "cs").utt == 2
            with pytest.raises(ServiceError, match="rate"):
                c.say("ahoj", rate=5.0)
            big = msgpack.packb({"op": "say", "v": 1, "lang": "cs", "text": "a" * (5 * 2**20)})
            reply = msgpack.unpackb(c.request_raw(big))
            assert reply["ok"] is False and "exceeds" in reply["error"]
            assert c.cancel().ok
        # over ZMQ_MAXMSGSIZE (16 MiB): libzmq drops that peer without a reply; the service goes on
        import zmq
        ctx = zmq.Context.instance()
        rogue = ctx.socket(zmq.REQ)
        rogue.linger = 0
        rogue.connect(p.ctl_endpoint)
        rogue.send(b"\x00" * (17 * 2**20))
        assert not rogue.poll(500)
        rogue.close(0)
        with Client(p.ctl_endpoint, timeout_ms=5000) as c:
            assert c.ping().ok
        p.stop()
        t.join(5)
        assert not t.is_alive() and p.closed
    finally:
        p.stop()
        p.close()


def test_espeak_audio_goes_out_on_the_audio_channel_in_sync(port):
    r = ProducerRig(port, engine="espeak")
    try:
        ok = r.p.say("Dobrý den")
        r.run_until(r.clock() + 2 * 10**9)
        anim = synthesize("Dobrý den", engine="espeak")
        audio = r.messages(Audio)
        # espeak-ng is not bit-exact between runs (a sample more or less), so compare the shape
        total = sum(len(a.pcm) for a in audio)
        assert audio and abs(total - len(anim.audio.pcm())) <= 0.01 * total
        samples = 0
        for a in audio:   # contiguous chunks, each presented at its own media time
            assert a.t_ns == samples * 10**9 // a.rate and a.pts_ns == ok.start_pts_ns + a.t_ns
            assert a.rate == anim.audio.rate and a.channels == 1
            samples += len(a.pcm) // 2
        end = r.messages(End)[0]
        assert end.pts_ns >= ok.start_pts_ns + samples * 10**9 // audio[0].rate  # end waits for the audio
    finally:
        r.close()


def test_curve_encrypts_the_control_socket_too(tmp_path):
    import threading

    import zmq
    import zmq.auth

    from fapstream.client import Client
    from fapstream.errors import TransportError
    from fapstream.transport import load_key

    if not zmq.has("curve"):
        pytest.skip("libzmq without CurveZMQ")
    public_file, secret_file = zmq.auth.create_certificates(str(tmp_path), "server")
    p = Producer("tcp://127.0.0.1:0", "tcp://127.0.0.1:0", synthesize=synthesize,
                 curve_secret_key=load_key(secret_file, secret=True))
    t = threading.Thread(target=p.run, daemon=True)
    t.start()
    try:
        with Client(p.ctl_endpoint, curve_server_key=load_key(public_file)) as c:
            assert c.ping().ok
        with Client(p.ctl_endpoint, timeout_ms=300) as plain, pytest.raises(TransportError, match="no reply"):
            plain.ping()
    finally:
        p.stop()
        t.join(5)


def test_threaded_run_until_returns_open_and_stop_shuts_down(port):
    """In real time (the sender thread) ``run(until_ns=...)`` returns with the producer open,
    so a caller can run it in slices (as benchmarks/stream.py does); ``stop()`` then ``run()``
    shuts it down with an 'end' for what was speaking."""
    import time

    p = Producer(f"tcp://127.0.0.1:{port}", None, fps=25)
    sub = Subscriber(p.pub_endpoint, stream="default")
    try:
        assert p.publisher.wait_for_subscriber(5000)
        ok = p.say("Dobrý den, já jsem mluvící hlava.")
        for _ in range(2):
            p.run(until_ns=time.monotonic_ns() + 300_000_000)
            assert not p.closed
        p.stop()
        p.run()
        assert p.closed
        got = []
        while (m := sub.recv(timeout_ms=500)) is not None:
            got.append(m)
        assert sum(isinstance(m, Frame) and m.utt == ok.utt for m in got) >= 10   # it kept speaking
        ends = [m for m in got if isinstance(m, End)]
        assert [(e.utt, e.reason) for e in ends] == [(ok.utt, "cancelled")]
    finally:
        sub.close()
        p.close()


def _frames_with_warm_ups(port, text, seconds, warm, between=None, **rig_kw):
    """Speak *text* for *seconds* on a manual clock, the frames' (seq, utt, pts, fap, mask),
    and the producer's ``sent_ahead``. With *warm*, ``_prewarm`` runs 0.2 ms before every
    due time, as the threaded sender calls it; *between(rig)* then runs before the clock
    reaches the due time."""
    r = ProducerRig(port, **rig_kw)
    try:
        r.p.say(text)
        end = r.clock() + int(seconds * 1e9)
        while r.clock() < end:
            due = r.p.step()
            r._collect()
            nxt = min(max(due, r.clock() + 1), end)
            if warm:
                r.clock.now_ns = max(r.clock(), nxt - 200_000)
                r.p._prewarm()
            if between is not None:
                between(r)
            r.clock.now_ns = nxt
        r.p.step()
        r._collect()
        return [(f.seq, f.utt, f.pts_ns, f.fap, f.mask) for f in r.messages(Frame)], r.p.sent_ahead
    finally:
        r.close()


@pytest.mark.parametrize("idle", [False, True])
def test_the_senders_warm_up_before_a_due_time_changes_nothing_sent(ports, idle):
    # the threaded sender calls _prewarm just before each due time: it drains the
    # subscription notices and builds and encodes the next frame, which then goes out as
    # built at its due time (issue 18). On a manual clock, with and without those calls,
    # the frames are the same (but for wall_ns: a frame built ahead says its due time's).
    (plain, _), (warmed, _) = (_frames_with_warm_ups(port, "Dobrý den.", 2, warm, idle=idle, seed=3)
                               for port, warm in ((ports[0], False), (ports[1], True)))
    assert len(plain) > 20
    assert warmed == plain


@pytest.mark.parametrize("request_between", [False, True])
def test_a_frame_built_ahead_is_sent_as_built_only_if_no_request_came_between(ports, request_between):
    # _prewarm builds the next frame before its due time; a request on another thread
    # (here a cancel, whose fade-out changes the very next frame without changing which
    # frame is next) must make the sender build it again. The frames equal those of a
    # producer that never builds ahead, and the built one went out only when nothing came.
    import threading

    def frames(port, warm):
        ticks = []

        def cancel_once(r):   # at the 25th due time (a second in at 25 fps), from another thread
            ticks.append(1)
            if request_between and len(ticks) == 25:
                t = threading.Thread(target=r.p.cancel)
                t.start()
                t.join()

        got, ahead = _frames_with_warm_ups(port, "Dobrý den, jak se máš?", 3, warm, cancel_once, seed=3)
        return got, ahead, request_between and len(ticks) >= 25

    (plain, ahead0, _), (warmed, ahead, cancelled) = frames(ports[0], False), frames(ports[1], True)
    assert cancelled == request_between
    assert len(plain) > 20 and ahead0 == 0
    assert warmed == plain
    # every frame but the first went out as built, except the one the cancel came before
    assert ahead == len(warmed) - 1 - request_between
