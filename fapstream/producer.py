"""The streaming service (DESIGN §6): a queue of utterances published live as FAP frames.

``Producer`` owns a data socket (``Publisher``, PUB at ``protocol.DEFAULT_DATA_ENDPOINT``)
and a control socket (REP at ``protocol.DEFAULT_CONTROL_ENDPOINT``). It

- answers ``say``, ``phonemes`` (bring-your-own timing), ``cancel``, ``status``
  and ``ping``; anything malformed, unknown or over 4 MiB gets
  ``{"ok": false, "error": "..."}`` and the service carries on;
- queues utterances (``interrupt`` cancels the current one and goes first);
- publishes ``hello`` (at start and every second), ``utterance``, ``frame`` s
  and ``audio`` chunks paced toward absolute presentation times and sent
  ``lead_ns`` ahead of them (each target is absolute, so lateness never
  accumulates), ``end``, and a ``heartbeat`` every 250 ms at all times;
- on ``cancel`` ramps from the last frame sent to the rest face within 150 ms
  of media time, then sends ``end`` with reason ``cancelled``.

Time is injected: ``clock`` (monotonic ns) stamps and paces everything,
``sleep`` (seconds) waits when given; the synthesis function is injected too
(default ``fapstream.synth.synthesize``), so the service runs on a manual clock
in tests. ``step()`` sends whatever is due now and returns when the next thing
is due; ``run()`` loops over it and the control socket until ``stop()``.

>>> with Producer() as p:          # doctest: +SKIP
...     p.run()                    # until p.stop() (the CLI wires SIGINT/SIGTERM to it)

Next: ``fapstream.client`` (talk to it), ``fapstream.transport`` (listen to it).
"""
from __future__ import annotations

import logging
import secrets
import threading
import time
from collections import deque
from dataclasses import dataclass, field
from typing import Any, Callable, Sequence

import msgspec
import numpy as np
import zmq

from .artic import ARTIC_PARAMS, TONGUE_PARAMS
from .coart import ramp_keep
from .errors import DecodeError, FapStreamError, TransportError
from .messages import MessageBuilder, audio_chunks
from .phones import language
from .protocol import (
    CANCEL_RAMP_NS,
    CONTROL_BATCH,
    DEFAULT_CONTROL_ENDPOINT,
    DEFAULT_DATA_ENDPOINT,
    HEARTBEAT_NS,
    HELLO_NS,
    LEAD_NS,
    MAX_CONTROL_MESSAGE,
    MAX_ERROR_TEXT,
    MAX_QUEUE_BYTES,
    MAX_QUEUE_JOBS,
    MAX_SAY_TEXT,
    MAX_UTTERANCE_NS,
    check_fps,
)
from .synth import check_duration
from .transport import DEFAULT_HWM, Publisher
from .utterance import AudioClip, Utterance
from .wire import (
    EVENT_DECODER,
    REQUEST_DECODER,
    Behave,
    BmlReq,
    Cancel,
    Encoder,
    ErrorReply,
    Frame,
    Heartbeat,
    Hello,
    OkBehave,
    OkCancel,
    OkPing,
    OkSay,
    OkStatus,
    PhonemesReq,
    Ping,
    Say,
    Segment,
    Signs,
    Status,
)
from .behaviour.live import CAPS

__all__ = ["Producer", "HEARTBEAT_NS", "HELLO_NS", "CANCEL_RAMP_NS", "LEAD_NS"]

log = logging.getLogger(__name__)

_MAX_WAIT_NS = 50_000_000      # never wait longer than this, so stop() is noticed quickly
_SPIN_MIN_NS = 50_000          # the sender wakes this much earlier than it needs to warm up, spins the rest
_SPIN_MAX_NS = 1_000_000       # ... and at most this long before it: the spin holds the GIL
_READY_SLACK_NS = 200_000      # a frame built for its due time goes out as built up to this late
_HELLO_MIN_GAP_NS = 100_000_000  # a new subscription brings a hello at once, at most this often
# queue accounting: a frame template costs about this many bytes in memory (a msgspec
# Struct with its fap/mask bytes and lists, measured ~1 KB with tongue/artic values)
_FRAME_BYTES = 1024


class _StateLock:
    """The producer's state lock (reentrant), counting how often a thread other than the
    one that built the next frame ahead of time took it (``Producer._prewarm``). That
    frame is sent as built only when no other thread held the lock since: no request
    can have changed what it shows."""

    __slots__ = ("_lock", "builder", "others")

    def __init__(self) -> None:
        self._lock = threading.RLock()
        self.builder = 0     # the thread ident of the last _prewarm
        self.others = 0

    def __enter__(self) -> None:
        self._lock.acquire()
        if threading.get_ident() != self.builder:
            self.others += 1

    def __exit__(self, *exc: Any) -> None:
        self._lock.release()


@dataclass(eq=False)   # a job is itself: equal only to itself (the queue, _send_built's key)
class _Job:
    """One synthesized utterance waiting for or in playback."""

    utt: int
    utterance: Utterance
    frames: list[Frame]            # templates: pts_ns = t_ns, stamped at send
    audio: AudioClip | None
    duration_ns: int
    # playback state
    start_pts_ns: int = -1
    i_frame: int = 0
    audio_chunks: list[tuple[int, bytes]] = field(default_factory=list)  # (t_ns, pcm)
    i_audio: int = 0
    last_sent: Frame | None = None
    end_reason: str = "done"
    bytes: int = 0                 # what it holds in memory (queue accounting)
    plan: Any = None                 # behaviour: a realized BML block (fapstream.behaviour.live.Plan)
    feedback: deque = field(default_factory=deque)  # its Feedback messages, sent with the frames


def _clip(a) -> AudioClip:
    """A request's ``AudioIn`` as an ``AudioClip``."""
    samples = np.frombuffer(a.pcm, dtype="<i2").astype(np.int16)
    return AudioClip(samples if a.channels == 1 else samples.reshape(-1, a.channels), a.rate)


class Producer:
    """The live FAP streaming service.

    Parameters
    ----------
    pub : data endpoint to bind (PUB), default loopback ``protocol.DEFAULT_DATA_ENDPOINT``.
    ctl : control endpoint to bind (REP), or None for a library-only producer
        driven by method calls (``say``, ``cancel`` ...).
    stream : stream name (``[A-Za-z0-9_.-]{1,64}``).
    fps : frame rate in frames per second (25, 50, 60 ...).
    model, engine : passed to *synthesize* (``targets``/``cm``/path, ``rules``/``espeak``).
    lead_ns : how far ahead of its ``pts_ns`` a frame or audio chunk is sent.
    synthesize : ``f(text_or_utterance, lang=, fps=, model=, engine=, rate=) -> Animation``
        (default ``fapstream.synth.synthesize``).
    clock : monotonic clock in ns; ``wall_clock``: wall clock in ns (stamps only).
    sleep : ``sleep(seconds)``; None waits on the control socket instead (real time).
    hwm : send high-water mark per subscriber, in messages (drops are counted).
    curve_secret_key : CurveZMQ secret key (z85) to encrypt both sockets.
    """

    def __init__(self, pub: str = DEFAULT_DATA_ENDPOINT, ctl: str | None = DEFAULT_CONTROL_ENDPOINT, *,
                 stream: str = "default", fps: float = 25, model: str = "targets",
                 engine: str = "rules", lead_ns: int = LEAD_NS,
                 synthesize: Callable[..., Any] | None = None,
                 clock: Callable[[], int] = time.monotonic_ns,
                 wall_clock: Callable[[], int] = time.time_ns,
                 sleep: Callable[[float], None] | None = None, hwm: int = DEFAULT_HWM,
                 curve_secret_key: bytes | None = None,
                 tongue_names: Sequence[str] = TONGUE_PARAMS,
                 artic_names: Sequence[str] = ARTIC_PARAMS,
                 context: zmq.Context | None = None, zap_domain: str | None = None,
                 idle: bool = False, seed: int = 0) -> None:
        fps = check_fps(fps)
        if lead_ns < 0:
            raise ValueError(f"lead_ns must be >= 0, got {lead_ns}")
        self.stream = stream
        self.fps = float(fps)
        self.model = model
        self.engine = engine
        self.lead_ns = int(lead_ns)
        self.clock = clock
        self.wall_clock = wall_clock
        self.session = secrets.randbits(63)
        self.tongue_names = list(tongue_names)
        self.artic_names = list(artic_names)
        self.requests = 0
        self.errors = 0
        self._synth = synthesize
        self._sleep = sleep
        self._stop = False
        self._halt = False   # the threaded sender's own stop (see _run_threaded)
        self._closed = True
        self._enc = Encoder()
        self._queue: deque[_Job] = deque()
        self._current: _Job | None = None
        self._queue_bytes = 0       # queued + current jobs (MAX_QUEUE_BYTES)
        # threads (run() in real time): the sender owns the data socket; the control thread
        # hands it messages through _outbox. _lock guards the queue and playback state.
        self._lock = _StateLock()
        self._outbox: deque[Any] = deque()
        self._wake = threading.Event()
        self._sender: threading.Thread | None = None
        self._prewarmed = False  # the sender drained the publisher just before a due time
        # ... and built and encoded the next frame: (key, frame, topic, payload, lock count, due)
        self._built: tuple[Any, ...] | None = None
        self.sent_ahead = 0      # frames sent as _prewarm built them (the rest built when due)
        # what the sender learns of its wake-ups (_sender_loop): it starts by waking half
        # the most early, then adapts
        self._oversleep: deque[int] = deque([_SPIN_MAX_NS // 4] * 8, maxlen=64)
        self._warmup: deque[int] = deque([_SPIN_MAX_NS // 4] * 8, maxlen=64)
        self._early_ns = _SPIN_MAX_NS // 2
        self._subs_seen = 0
        self._last_hello_ns = -(1 << 62)
        self._next_utt = 1
        self._seq = {"frame": 0, "audio": 0}
        self._free_pts_ns = 0      # when the last scheduled utterance ends
        self._ctl = None
        ctx = context or zmq.Context.instance()
        self.publisher = Publisher(pub, hwm=hwm, curve_secret_key=curve_secret_key, context=ctx,
                                   streams=[stream], zap_domain=zap_domain)
        if ctl is not None:
            sock = ctx.socket(zmq.REP)
            try:
                sock.linger = 0
                sock.setsockopt(zmq.MAXMSGSIZE, MAX_CONTROL_MESSAGE)
                if curve_secret_key is not None:
                    sock.curve_server = True
                    sock.curve_secretkey = curve_secret_key
                if zap_domain is not None:
                    sock.zap_domain = zap_domain.encode()
                sock.bind(ctl)
            except zmq.ZMQError as e:
                sock.close(0)
                self.publisher.close()
                raise TransportError(f"cannot bind control socket to {ctl}: {e}") from e
            self._ctl = sock
        self.ctl_endpoint = None if self._ctl is None else self._ctl.getsockopt_string(zmq.LAST_ENDPOINT)
        self._closed = False
        now = clock()
        # behaviour hook (fapstream.behaviour.live): bml/behave ops, overlays, idle frames
        from .behaviour.live import LiveBehaviour
        self.behaviour = LiveBehaviour(fps=self.fps, stream=stream, idle=idle, seed=seed, origin_ns=now,
                                       model=model, engine=engine)
        self._idle_next_ns: int | None = now + self.lead_ns if idle else None  # next idle frame's pts
        self._idle_t0_ns = now + self.lead_ns
        self._next_hello_ns = now
        self._next_heartbeat_ns = now + HEARTBEAT_NS

    # -- properties --
    @property
    def pub_endpoint(self) -> str:
        return self.publisher.endpoint

    @property
    def dropped(self) -> int:
        return self.publisher.dropped

    @property
    def frame_period_ns(self) -> int:
        return round(1e9 / self.fps)

    @property
    def messages(self) -> MessageBuilder:
        """This stream's message builder (``fapstream.messages``: one for every sender)."""
        return MessageBuilder(fps=self.fps, stream=self.stream, session=self.session, lead_ns=self.lead_ns,
                              tongue_names=self.tongue_names, artic_names=self.artic_names,
                              wall_clock=self.wall_clock)

    def hello(self) -> Hello:
        hello = self.messages.hello(self.clock())
        caps = [c for c in CAPS if c != "idle" or self.behaviour.idle]  # DESIGN §6.1: what it offers
        return msgspec.structs.replace(hello, caps=caps)

    # -- control operations (library API; the REP socket maps onto these) --
    def say(self, text: str, lang: str = "cs", *, rate: float | None = None, voice: str | None = None,
            interrupt: bool = False) -> OkSay:
        """Queue *text* (synthesized now, so errors come back here); returns its utt and start.

        *rate* is the speaking rate (0.5..2.0); *voice* is accepted as the
        protocol allows it, but the built-in front ends have one voice each.
        """
        if len(text) > MAX_SAY_TEXT:  # refused before synthesis: it would not fit one utterance
            raise ValueError(f"text of {len(text)} characters is over the {MAX_SAY_TEXT}-character limit "
                             "of one 'say'; split the text")
        lang = language(lang)  # BCP-47: "en-US" speaks English (docs/protocol.md §8)
        self._check_room(0, interrupt)
        anim = self._synthesize(text, lang=lang, rate=1.0 if rate is None else rate)
        with self._lock:
            return self._enqueue(anim.utterance, anim.frames, anim.audio, interrupt)

    def phonemes(self, segments: Sequence[Segment], lang: str, *, audio: AudioClip | None = None,
                 interrupt: bool = False, text: str | None = None) -> OkSay:
        """Queue an utterance with the caller's own timing (a TTS, an aligner, a sign realizer).

        An utterance lasting over ``MAX_UTTERANCE_NS`` (10 min) is refused before synthesis.
        """
        lang = language(lang)  # BCP-47: "en-US" speaks English (docs/protocol.md §8)
        utterance = Utterance(lang=lang, segments=tuple(segments), text=text, audio=audio)
        duration_ns = max(utterance.duration_ns, audio.duration_ns if audio is not None else 0)
        check_duration(duration_ns, MAX_UTTERANCE_NS)   # the audio counts toward the limit too
        self._check_room(self._job_bytes(duration_ns, audio), interrupt)
        anim = self._synthesize(utterance, lang=lang, rate=1.0)
        with self._lock:
            return self._enqueue(anim.utterance, anim.frames, audio if audio is not None else anim.audio,
                                 interrupt)

    def _job_bytes(self, duration_ns: int, audio: AudioClip | None) -> int:
        n_frames = duration_ns * self.fps / 1e9 + 1
        return int(n_frames * _FRAME_BYTES) + (audio.samples.nbytes if audio is not None else 0)

    def _check_room(self, more_bytes: int, interrupt: bool) -> None:
        """Refuse (before synthesis) what the queue cannot hold: MAX_QUEUE_JOBS utterances,
        MAX_QUEUE_BYTES of frames and audio (a 600 s request at --fps 1000 holds ~0.6 GB)."""
        with self._lock:
            n = len(self._queue)
            if n >= MAX_QUEUE_JOBS and not interrupt:
                raise ValueError(f"the queue is full ({n} utterances waiting); try again later")
            if self._queue_bytes + more_bytes > MAX_QUEUE_BYTES:
                raise ValueError(f"the queue is full ({(self._queue_bytes + more_bytes) >> 20} MiB of "
                                 f"frames and audio over the {MAX_QUEUE_BYTES >> 20} MiB limit); "
                                 "try again later or send shorter utterances")

    def say_recording(self, text: str, lang: str, audio: AudioClip, *, interrupt: bool = False) -> OkSay:
        """Queue *audio*, a recording of *text*: force-aligned (``fapstream.align``), the face
        on its own timing, the recording sent as the audio. Refused over ``MAX_UTTERANCE_NS``."""
        from .align import align

        check_duration(audio.duration_ns, MAX_UTTERANCE_NS)
        utterance = align(audio, text, lang.split("-")[0]).utterance()
        anim = self._synthesize(utterance, lang=utterance.lang, rate=1.0)
        with self._lock:
            return self._enqueue(anim.utterance, anim.frames, utterance.audio, interrupt)

    def signs(self, items: Sequence[Any], lang: str = "cs", *, interrupt: bool = False) -> OkSay:
        """Queue sign-language non-manuals timed by a sign synthesizer (``fapstream.signing``).

        *items* are ``wire.SignItem`` s; their times count from the utterance's start.
        Unknown codes are logged as warnings and the rest plays.
        """
        from .signing import realize
        from .signing.realize import signs_from_request

        signs, timing = signs_from_request(items)
        duration_ns = max(t.end_ns for t in timing)
        check_duration(duration_ns, MAX_UTTERANCE_NS)
        self._check_room(self._job_bytes(duration_ns, None), interrupt)
        result = realize(signs, timing, lang=language(lang), fps=self.fps, model=self.model)
        for w in result.warnings:
            log.warning("signs: %s", w)
        anim = result.animation
        with self._lock:
            return self._enqueue(anim.utterance, anim.frames, None, interrupt)

    def cancel(self, utt: int | None = None) -> OkCancel:
        """Cancel the current utterance (ramp to rest, then ``end`` cancelled) or a queued one."""
        with self._lock:
            return self._cancel(utt)

    def _cancel(self, utt: int | None) -> OkCancel:
        cur = self._current
        if cur is not None and (utt is None or utt == cur.utt):
            self._cancel_current()
            return OkCancel(ok=True, utt=cur.utt)
        for job in self._queue:
            if job.utt == utt:
                self._queue.remove(job)
                self._queue_bytes -= job.bytes
                # never started: nothing to ramp, but a client waiting for its 'end' gets one
                self._send(self.messages.end(utt=job.utt, reason="cancelled", pts_ns=self.clock()))
                self._reschedule()
                return OkCancel(ok=True, utt=job.utt)
        return OkCancel(ok=True, utt=None)

    def status(self) -> OkStatus:
        with self._lock:
            cur = self._current
            return OkStatus(ok=True, state="speaking" if cur else "idle", utt=cur.utt if cur else None,
                            queue=[j.utt for j in self._queue], dropped=self.dropped)

    def ping(self) -> OkPing:
        return OkPing(ok=True, wall_ns=self.wall_clock())

    # text per language that loads each front end's tables once (cs/en are the front ends)
    WARM_UP_TEXTS = {"cs": "Dobrý den.", "en": "Hello there."}

    def warm_up(self, langs: Sequence[str] = ("cs", "en")) -> None:
        """Synthesize a short text per language before serving: the first English text on
        a cold process loads its front end and held the GIL for up to ~0.8 s at a time
        (measured), which would stall the sender thread. ``fapstream serve`` calls this
        before ``run()``; a front end that fails here is logged and fails again per request."""
        for lang in langs:
            try:
                self._synthesize(self.WARM_UP_TEXTS.get(lang, "a"), lang=lang, rate=1.0)
            except Exception as e:  # noqa: BLE001 - reported, the service still starts
                log.warning("warm-up of the %r front end failed: %s", lang, _one_line(e))

    def behave(self, req: BmlReq | Behave) -> OkBehave:
        """Realize a ``bml``/``behave`` request: queued like ``say`` (REPLACE interrupts and clears
        the queue), or — speech-less MERGE while speaking — laid over the playing utterance.
        Realized (synthesis included) off the lock; only the queue change holds it."""
        if self._synth is None:
            from .synth import synthesize
            self._synth = synthesize
        plan = self.behaviour.plan(req, synth=self._synth)
        check_duration(plan.duration_ns, MAX_UTTERANCE_NS)
        warnings = plan.warnings[:256] or msgspec.UNSET
        replace = plan.composition == "REPLACE"
        with self._lock:
            if replace:
                for job in list(self._queue):
                    self._cancel(job.utt)
                self.behaviour.clear()
            if not plan.has_speech and plan.composition == "MERGE" and self._current is not None:
                start = self.clock() + self.lead_ns
                self.behaviour.add_overlay(plan, start)
                return OkBehave(ok=True, utt=0, start_pts_ns=start, warnings=warnings)
            self._check_room(self._job_bytes(plan.duration_ns, plan.audio), replace)
            job_ok = self._enqueue(plan.utterance, plan.frames, plan.audio, replace, plan=plan)
        return OkBehave(ok=True, utt=job_ok.utt, start_pts_ns=job_ok.start_pts_ns, warnings=warnings)

    # -- request handling (bytes in, bytes out; never raises) --
    def handle(self, data: bytes) -> bytes:
        """Answer one control request; every failure becomes ``{"ok": false, "error": ...}``."""
        self.requests += 1
        try:
            req = REQUEST_DECODER.decode(data)
            reply = self._dispatch(req)
        except (FapStreamError, ValueError, KeyError, TypeError) as e:
            self.errors += 1
            reply = ErrorReply(ok=False, error=_one_line(e))
        except Exception as e:  # the service never dies of a request
            self.errors += 1
            log.error("control request failed: %s: %s", type(e).__name__, _one_line(e))  # one line, no paths
            reply = ErrorReply(ok=False, error=f"internal error: {_one_line(e)}")
        return self._enc.encode(reply)

    def _dispatch(self, req: Any) -> Any:
        if isinstance(req, Say):
            if req.audio is not msgspec.UNSET:  # voice hook (issue 17): a recording of the text
                return self.say_recording(req.text, req.lang, _clip(req.audio),
                                          interrupt=bool(_opt(req.interrupt)))
            return self.say(req.text, req.lang, rate=_opt(req.rate), voice=_opt(req.voice),
                            interrupt=bool(_opt(req.interrupt)))
        if isinstance(req, PhonemesReq):
            audio = None if req.audio is msgspec.UNSET else _clip(req.audio)
            return self.phonemes(req.segments, req.lang, audio=audio, interrupt=bool(_opt(req.interrupt)))
        if isinstance(req, Signs):
            return self.signs(req.signs, _opt(req.lang) or "cs", interrupt=bool(_opt(req.interrupt)))
        if isinstance(req, Cancel):
            return self.cancel(_opt(req.utt))
        if isinstance(req, Status):
            return self.status()
        if isinstance(req, Ping):
            return self.ping()
        if isinstance(req, (BmlReq, Behave)):
            return self.behave(req)
        raise DecodeError(f"unsupported op {type(req).__name__}")  # pragma: no cover

    # -- scheduling --
    def _synthesize(self, what: Any, *, lang: str, rate: float) -> Any:
        if self._synth is None:
            from .synth import synthesize

            self._synth = synthesize
        return self._synth(what, lang=lang, fps=self.fps, model=self.model, engine=self.engine, rate=rate)

    def _enqueue(self, utterance: Utterance, frames: Sequence[Frame], audio: AudioClip | None,
                 interrupt: bool, plan: Any = None) -> OkSay:
        frames = list(frames)
        self._check_utterance(utterance)
        period = self.frame_period_ns
        duration = max(utterance.duration_ns, (frames[-1].t_ns + period) if frames else 0,
                       audio.duration_ns if audio is not None else 0)
        job = _Job(utt=self._next_utt, utterance=utterance, frames=frames, audio=audio,
                   duration_ns=duration, bytes=len(frames) * _FRAME_BYTES
                   + (audio.samples.nbytes if audio is not None else 0), plan=plan)
        self._queue_bytes += job.bytes
        self._next_utt += 1
        if interrupt:
            if self._current is not None:
                self._cancel_current()
            self._queue.appendleft(job)
        else:
            self._queue.append(job)
        est = self._estimate_start(job)
        if self._current is None:
            self._start_next(self.clock())
        start = job.start_pts_ns if job.start_pts_ns >= 0 else est
        return OkSay(ok=True, utt=job.utt, start_pts_ns=start)

    def _check_utterance(self, u: Utterance) -> None:
        """Refuse now (an error reply) what subscribers would refuse later: too many segments,
        too long a text, a bad language tag, an ``utterance`` event over 64 KiB."""
        msg = self.messages.utterance(utt=2**64 - 1, lang=u.lang, text=u.text, segments=u.segments,
                                      start_pts_ns=2**63 - 1)
        try:
            EVENT_DECODER.decode(self._enc.encode(msg))  # the subscriber's own check
        except (DecodeError, ValueError) as e:
            raise ValueError(f"utterance would not reach subscribers ({len(u.segments)} segments): "
                             f"{e}; split the text") from e

    def _estimate_start(self, job: _Job) -> int:
        t = max(self.clock() + self.lead_ns, self._current_end_pts())
        for j in self._queue:
            if j is job:
                return t
            t += j.duration_ns
        return t  # pragma: no cover

    def _current_end_pts(self) -> int:
        cur = self._current
        if cur is None:
            return 0
        return cur.start_pts_ns + cur.duration_ns

    def _reschedule(self) -> None:
        self._free_pts_ns = self._current_end_pts()

    def _start_next(self, now: int) -> None:
        if self._current is not None:
            self._queue_bytes -= self._current.bytes
        if not self._queue:
            self._current = None
            return
        job = self._queue.popleft()
        job.start_pts_ns = max(now + self.lead_ns, self._free_pts_ns)
        job.audio_chunks = audio_chunks(job.audio)
        self._current = job
        self._free_pts_ns = job.start_pts_ns + job.duration_ns
        if job.plan is not None:
            job.feedback = deque(self.behaviour.feedback_for(job.plan, job.utt, job.start_pts_ns))
        u = job.utterance
        self._send(self.messages.utterance(utt=job.utt, lang=u.lang, text=u.text, segments=u.segments,
                                           start_pts_ns=job.start_pts_ns))

    def _cancel_current(self) -> None:
        job = self._current
        assert job is not None
        if job.end_reason == "cancelled":
            # already ramping: a second ramp from a ramp frame would end later than
            # 150 ms after the first cancel
            return
        job.end_reason = "cancelled"
        job.audio_chunks = job.audio_chunks[:job.i_audio]  # unsent audio is dropped
        last = job.last_sent
        period = self.frame_period_ns
        if last is None:  # nothing shown yet: the face is at rest already
            job.frames = job.frames[:job.i_frame]
            job.duration_ns = max(0, self.clock() + self.lead_ns - job.start_pts_ns)
        else:
            keeps = ramp_keep(period, CANCEL_RAMP_NS).tolist()  # the one cancel ramp (fapstream.coart)
            n = len(keeps)
            base = np.frombuffer(last.fap, dtype="<i4").astype(np.float64)
            ramp = []
            for k, keep in enumerate(keeps, 1):
                fap = np.rint(base * keep).astype("<i4")
                ramp.append(msgspec.structs.replace(
                    last, t_ns=last.t_ns + k * period, fap=fap.tobytes(),
                    tongue=[x * keep for x in last.tongue],
                    artic=last.artic if last.artic is msgspec.UNSET else [x * keep for x in last.artic],
                    phone=msgspec.UNSET, viseme=[0, 0, 0] if k == n else last.viseme))
            job.frames = job.frames[:job.i_frame] + ramp
            job.duration_ns = ramp[-1].t_ns + period
        self._free_pts_ns = job.start_pts_ns + job.duration_ns

    def step(self) -> int:
        """Send everything due now on *clock*; returns the clock time (ns) when more is due."""
        with self._lock:
            return self._step()

    def _step(self) -> int:
        now = self.clock()
        while self._outbox:   # what the control thread queued (utterance, end) goes first
            self._send_now(self._outbox.popleft())
        pub = self.publisher
        if self._prewarmed:   # the sender's warm-up drained just now
            self._prewarmed = False
        else:
            pub.drain()       # a bounded batch of subscription notices
        if pub.new_subscriptions != self._subs_seen:   # a new listener learns fps/names at once
            self._subs_seen = pub.new_subscriptions
            self._next_hello_ns = min(self._next_hello_ns, self._last_hello_ns + _HELLO_MIN_GAP_NS)
        if now >= self._next_hello_ns:
            self._send(self.hello())
            self._last_hello_ns = now
            self._next_hello_ns = now + HELLO_NS
        if now >= self._next_heartbeat_ns:
            self._send(Heartbeat(v=1, stream=self.stream, pts_ns=now, wall_ns=self.wall_clock()))
            self._next_heartbeat_ns = now + HEARTBEAT_NS
        due = min(self._next_hello_ns, self._next_heartbeat_ns)
        horizon = now + self.lead_ns
        for m in self.behaviour.due_feedback(horizon):
            self._send(m)
        if self._current is None:
            return min(due, self._between_utterances(now))
        while self._current is not None:
            job = self._current
            t_frame = (job.start_pts_ns + job.frames[job.i_frame].t_ns
                       if job.i_frame < len(job.frames) else None)
            t_audio = (job.start_pts_ns + job.audio_chunks[job.i_audio][0]
                       if job.i_audio < len(job.audio_chunks) else None)
            if t_frame is None and t_audio is None:
                end_pts = job.start_pts_ns + job.duration_ns
                if end_pts > horizon:
                    due = min(due, end_pts - self.lead_ns)
                    break
                while job.feedback:
                    self._send(job.feedback.popleft())
                self._send(self.messages.end(utt=job.utt, reason=job.end_reason, pts_ns=end_pts))
                if self._idle_next_ns is not None:
                    self.behaviour.utterance_ended(end_pts)
                    self._idle_next_ns = self._idle_t0_ns = end_pts
                self._start_next(now)
                continue
            # the earlier of the next frame and the next audio chunk
            if t_audio is not None and (t_frame is None or t_audio <= t_frame):
                if t_audio > horizon:
                    due = min(due, t_audio - self.lead_ns)
                    break
                t_ns, pcm = job.audio_chunks[job.i_audio]
                clip = job.audio
                self._send(self.messages.audio_chunk(utt=job.utt, seq=self._next_seq("audio"), t_ns=t_ns,
                                                     pts_ns=t_audio, rate=clip.rate, channels=clip.channels,
                                                     pcm=pcm))
                job.i_audio += 1
            else:
                if t_frame > horizon:
                    due = min(due, t_frame - self.lead_ns)
                    break
                while job.feedback and job.feedback[0].pts_ns <= t_frame:
                    self._send(job.feedback.popleft())
                seq = self._next_seq("frame")
                frame = self._send_built((job, job.i_frame, seq), now)
                if frame is None:
                    frame = self._job_frame(job, seq)
                    self._send(frame)
                job.last_sent = frame
                job.i_frame += 1
        return due

    def _job_frame(self, job: _Job, seq: int, wall_ns: int | None = None) -> Frame:
        """The next frame of *job* as it goes out, with *seq*."""
        tmpl = job.frames[job.i_frame]
        frame = msgspec.structs.replace(tmpl, stream=self.stream, utt=job.utt, seq=seq,
                                        pts_ns=job.start_pts_ns + tmpl.t_ns,
                                        wall_ns=self.wall_clock() if wall_ns is None else wall_ns)
        return self.behaviour.decorate(frame)

    def _idle_frame(self, seq: int, wall_ns: int | None = None) -> Frame:
        pts = self._idle_next_ns
        assert pts is not None
        return self.behaviour.idle_frame(pts_ns=pts, seq=seq, t_ns=pts - self._idle_t0_ns,
                                         wall_ns=self.wall_clock() if wall_ns is None else wall_ns)

    def _send_built(self, key: tuple[Any, ...], now: int) -> Frame | None:
        """Send the frame ``_prewarm`` built ahead of its due time, if it is the one due now
        (same *key*: job, index and seq, or the idle frame's pts and seq), no other thread
        took the lock since (no request changed the state), and it is due now (its
        ``wall_ns`` was set for its due time); returns it, or None when it must be built."""
        built, self._built = self._built, None
        if (built is None or built[0] != key or built[4] != self._lock.others
                or now - built[5] > _READY_SLACK_NS or threading.get_ident() != self._lock.builder):
            return None
        self.publisher.send_prepared(built[2], built[3])
        self.sent_ahead += 1
        return built[1]

    def _between_utterances(self, now: int) -> int:
        """The sender's hook for frames between utterances: called on every tick while
        nothing is speaking; returns when it next wants to run. With idle life on
        (``idle=True``, ``fapstream serve`` by default) it sends the living face's frames
        (utt 0, blinks, glances, head drift), strictly before any utterance start;
        otherwise nothing (the face rests)."""
        if self._idle_next_ns is None:
            return now + _MAX_WAIT_NS
        horizon = now + self.lead_ns
        period = self.frame_period_ns
        while self._idle_next_ns < horizon:
            seq = self._next_seq("frame")
            if self._send_built((self._idle_next_ns, self._idle_t0_ns, seq), now) is None:
                self._send(self._idle_frame(seq))
            self._idle_next_ns += period
        return self._idle_next_ns - self.lead_ns

    def _next_seq(self, channel: str) -> int:
        s = self._seq[channel]
        self._seq[channel] = s + 1
        return s

    def _send(self, msg: Any) -> None:
        """Send now on the sender thread; from another thread hand it to the sender (the data
        socket is used by one thread only) and wake it."""
        sender = self._sender
        if sender is not None and threading.current_thread() is not sender:
            self._outbox.append(msg)
            self._wake.set()
            return
        self._send_now(msg)

    def _send_now(self, msg: Any) -> None:
        try:
            self.publisher.send(msg)
        except ValueError as e:  # over the 64 KiB data limit: counted and logged, the stream goes on
            self.errors += 1
            log.error("%s not sent: %s", type(msg).__name__, _one_line(e))

    # -- the service loop --
    def poll_control(self, timeout_ms: int = 0, max_batch: int = CONTROL_BATCH) -> int:
        """Answer up to *max_batch* waiting control requests (waiting up to *timeout_ms* for
        the first): a flood of requests is worked off a bounded batch per tick."""
        if self._ctl is None:
            return 0
        n = 0
        while n < max_batch and self._ctl.poll(timeout_ms if n == 0 else 0, zmq.POLLIN):
            parts = self._ctl.recv_multipart()
            if len(parts) != 1:
                self.errors += 1
                reply = self._enc.encode(ErrorReply(ok=False, error=f"a request is one frame, got {len(parts)}"))
            else:
                reply = self.handle(parts[0])
            self._ctl.send(reply)
            n += 1
        return n

    def run(self, *, until_ns: int | None = None) -> None:
        """Serve until ``stop()``, then ``shutdown()``; or until *until_ns* on *clock*, then
        return with the producer still open (``run`` again goes on where it left off).

        In real time (no *sleep* given) frames are paced by a dedicated sender thread on
        its own clock while this thread answers control requests and synthesizes, so no
        request (a flood of pings, a long text, a cold front end) delays a frame. With
        an injected *sleep* (tests on a manual clock) one thread does both, in turn.
        """
        if self._sleep is None:
            self._run_threaded(until_ns)
            return
        try:
            while not self._stop:
                due = self.step()
                now = self.clock()
                if until_ns is not None:
                    if now >= until_ns:
                        break
                    due = min(due, until_ns)
                wait_ns = max(0, min(due - now, _MAX_WAIT_NS))
                if self._sleep is not None:
                    self.poll_control(0)
                    if wait_ns:
                        self._sleep(wait_ns / 1e9)
                elif self._ctl is not None and wait_ns >= 1_000_000:
                    # whole ms on the control socket (floor: never wake late), the rest below
                    self.poll_control(wait_ns // 1_000_000)
                else:
                    self.poll_control(0)
                    if wait_ns:
                        time.sleep(wait_ns / 1e9)
        finally:
            if self._stop:
                self.shutdown()

    def _run_threaded(self, until_ns: int | None) -> None:
        self._halt = False   # the sender's own stop: until_ns reached, or _stop_sender
        self._sender = threading.Thread(target=self._sender_loop, args=(until_ns,),
                                        name="fapstream-sender", daemon=True)
        self._sender.start()
        try:
            while not self._stop and not self._halt and self._sender.is_alive():
                if self._ctl is None:
                    time.sleep(_MAX_WAIT_NS / 1e9)
                else:
                    self.poll_control(_MAX_WAIT_NS // 1_000_000)
                    time.sleep(0)   # a flood of requests: let the sender have the GIL between batches
        finally:
            self._stop_sender()
            if self._stop:   # stop() (a signal): shutdown; until_ns reached: stay open
                self.shutdown()

    def _sender_loop(self, until_ns: int | None) -> None:
        """The sender: everything due goes out, then it sleeps until the next due time.

        A sleeping thread wakes late: on this project's VM a timed wait overshoots by
        0.1-0.3 ms, and its first zmq calls run ~20x slower than warm ones; both were
        every subscriber's latency (measured in ``docs/performance.md``). So the sender
        sleeps until a little before the due time (*early*: the 90th percentiles of its
        recent oversleeps and warm-ups plus ``_SPIN_MIN_NS``, at most ``_SPIN_MAX_NS``),
        warms up (``_prewarm``) and spins the rest on the clock, holding the GIL for at
        most that long; a request or ``stop()`` ends the spin at once.
        """
        clock = self.clock
        # recent oversleeps and warm-up times (ns), kept on the producer so that run()
        # in slices (run(until_ns=...)) does not start learning again: the sender wakes
        # their 90th percentiles plus _SPIN_MIN_NS before a due time
        oversleep, warmup = self._oversleep, self._warmup
        early = self._early_ns
        woken = 0
        while not self._stop and not self._halt:
            due = self.step()
            now = clock()
            if until_ns is not None:
                if now >= until_ns:
                    self._halt = True
                    break
                due = min(due, until_ns)
            wait_ns = min(due - now, _MAX_WAIT_NS)
            if wait_ns <= 0:
                continue
            if wait_ns > early:
                target = due - early
                self._wake.wait((target - now) / 1e9)
                if self._wake.is_set():
                    self._wake.clear()
                    continue
                if wait_ns >= _MAX_WAIT_NS:   # a capped wait wakes for stop(), not for a frame
                    continue
                woke = clock()
                self._prewarm()
                if woke >= target:
                    oversleep.append(woke - target)
                    warmup.append(clock() - woke)
                    woken += 1
                    if woken % 16 == 0:
                        early = self._early_ns = min(_SPIN_MAX_NS, _p90(oversleep) + _p90(warmup) + _SPIN_MIN_NS)
            wake, mono = self._wake, time.monotonic_ns
            give_up = mono() + _SPIN_MAX_NS   # (real time: an injected clock need not advance)
            while clock() < due and not wake.is_set() and mono() < give_up:
                pass

    def _prewarm(self) -> None:
        """Just before a due time: read the subscription notices and the socket's state now,
        and build and encode the next frame, so that at the due time the frame goes out at
        once (``_send_built``) and the zmq calls run warm. The first zmq call after a sleep
        of one frame period costs ~110 us on this VM against ~6 us warm, and building the
        frame after a sleep ~30 us (measured in ``docs/performance.md``); paid here, both
        are off every frame's latency. Building a frame has no side effects: a frame that
        is not sent as built (a request came, or it is late) is built again when due."""
        with self._lock:
            pub = self.publisher
            if pub.closed:
                return
            self._lock.builder = threading.get_ident()
            pub.drain()
            self._prewarmed = True
            job, seq = self._current, self._seq["frame"]
            self._built = None
            try:
                if job is not None and job.i_frame < len(job.frames):
                    due = job.start_pts_ns + job.frames[job.i_frame].t_ns - self.lead_ns
                    key: tuple[Any, ...] = (job, job.i_frame, seq)
                    frame = self._job_frame(job, seq, self._wall_at(due))
                elif job is None and self._idle_next_ns is not None:
                    due = self._idle_next_ns - self.lead_ns
                    key = (self._idle_next_ns, self._idle_t0_ns, seq)
                    frame = self._idle_frame(seq, self._wall_at(due))
                else:
                    return
                topic, payload = pub.prepare(frame)
            except ValueError:   # over the data limit: step() counts and logs it when it is due
                return
            self._built = (key, frame, topic, payload, self._lock.others, due)

    def _wall_at(self, due_ns: int) -> int:
        """The wall clock (ns) at *due_ns* on the producer's clock: a frame built ahead says
        when it is sent (``wall_ns``, "at send")."""
        now = self.clock()
        return self.wall_clock() + max(0, due_ns - now)

    def _stop_sender(self) -> None:
        sender = self._sender
        if sender is not None:
            self._halt = True
            self._wake.set()
            if sender is not threading.current_thread():
                sender.join(5)
            self._sender = None

    def stop(self) -> None:
        """Ask ``run()`` to finish (safe from a signal handler)."""
        self._stop = True
        self._wake.set()

    def shutdown(self) -> None:
        """Send ``end`` (reason cancelled) for the running and every queued utterance, then close.

        A client waiting for the ``end`` of an utterance it queued always gets one.
        """
        if self._closed:
            return
        self._stop_sender()
        while self._outbox:
            self._send_now(self._outbox.popleft())
        jobs = ([self._current] if self._current is not None else []) + list(self._queue)
        for job in jobs:
            self._send(self.messages.end(utt=job.utt, reason="cancelled", pts_ns=self.clock()))
        self._current = None
        self._queue.clear()
        self.close()

    # -- lifecycle --
    @property
    def closed(self) -> bool:
        return self._closed

    def close(self) -> None:
        if not self._closed:
            self._closed = True
            if self._ctl is not None:
                self._ctl.close(0)
            self.publisher.close()

    def __enter__(self) -> Producer:
        return self

    def __exit__(self, *exc: Any) -> None:
        self.shutdown()

    def __repr__(self) -> str:
        state = "closed" if self._closed else ("speaking" if self._current else "idle")
        return (f"<Producer stream={self.stream!r} pub={self.pub_endpoint} ctl={self.ctl_endpoint} "
                f"fps={self.fps:g} {state} queue={len(self._queue)} dropped={self.dropped}>")


def _p90(values: deque[int]) -> int:
    return sorted(values)[len(values) * 9 // 10]


def _opt(value: Any) -> Any:
    return None if value is msgspec.UNSET else value


def _one_line(e: BaseException) -> str:
    """The first line of *e*, at most MAX_ERROR_TEXT characters: an error reply never echoes
    a huge input back (a 3 MiB bad 'op' once got a 3 MiB reply)."""
    if isinstance(e, KeyError) and len(e.args) == 1:
        e = Exception(e.args[0])  # str(KeyError) would quote the message
    text = str(e).strip().splitlines()
    line = text[0] if text else type(e).__name__
    if len(line) > MAX_ERROR_TEXT:
        line = line[:MAX_ERROR_TEXT - 30] + f"... ({len(line)} characters)"
    return line
