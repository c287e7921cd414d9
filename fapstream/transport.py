"""ZeroMQ data sockets of wire protocol v1 (DESIGN §6): ``Publisher`` and ``Subscriber``.

A ``Publisher`` binds (loopback by default) and sends two-frame messages
``[b"<stream>/<channel>", msgpack payload]``. It never blocks on a slow
subscriber: the send high-water mark is finite, and a subscriber whose pipe is
full misses the message (it sees the seq gap) while every other subscriber still
gets it. The publisher is an XPUB socket with ``ZMQ_XPUB_NODROP``, so libzmq
reports such an overflow instead of hiding it; it is counted in
``Publisher.dropped`` and the message is re-sent with NODROP off for that one
send, which skips only the full pipes (one slow subscriber never starves the rest).

A ``Subscriber`` connects, subscribes to ``"<stream>/"`` and is an iterator of
typed messages (``Frame``, ``Hello``, ``UtteranceMsg``, ``End``, ``Heartbeat``,
``Audio``). It delivers, it does not schedule: messages come out as they arrive.
It counts sequence gaps per channel (``dropped``) and undecodable payloads
(``malformed``, skipped unless ``strict=True``), and after 750 ms without any
message it yields a local ``fapstream.consumer.Lost`` followed by one neutral
frame (every FAP undriven) so a consumer relaxes the face.

>>> with Publisher(DEFAULT_DATA_ENDPOINT) as pub, \\
...      Subscriber(DEFAULT_DATA_ENDPOINT, stream="default") as sub:   # doctest: +SKIP
...     pub.send(frame)
...     msg = sub.recv(timeout_ms=1000)

Clocks are injected (``clock=time.monotonic_ns``): the silence that declares a
producer lost is measured on that clock, so tests run it on a manual clock.
``fapstream.aio.Subscriber`` is the asyncio twin (same names and signatures).

Next: ``fapstream.producer`` (the service), ``fapstream.log`` (record/replay).
"""
from __future__ import annotations

import re
import time
from collections import deque
from pathlib import Path
from typing import Any, Callable, Iterable, Iterator

import msgspec
import zmq

from .errors import DecodeError, TransportError
from .protocol import (
    CURVE_HANDSHAKE_MAX,
    DEFAULT_DATA_ENDPOINT,
    LOST_AFTER_NS,
    MAX_DATA_MESSAGE,
    MAX_SEQ_JUMP,
    MAX_SUBSCRIPTION,
    MAX_SUBSCRIPTIONS,
)
from .wire import (CHANNELS, FAP_BYTES, FAST_DECODE_ERRORS, MASK_BYTES, STREAM_RE, Encoder, Frame, Hello, Lost,
                   channel_of, decode_frame_fast, receive_decoder_for_topic, split_topic, topic)

__all__ = ["Publisher", "Subscriber", "SubscriberCore", "load_key", "load_keypair", "DEFAULT_HWM",
           "LOST_AFTER_NS", "neutral_frame", "read_message"]

DEFAULT_HWM = 1000             # messages per subscriber pipe (~16 s at 60 fps): finite, never blocks
# pyzmq's own send, under its Python-level wrapper (zmq.Socket.send adds routing_id/group
# handling, which a PUB socket never uses): ~0.25 us less per part, measured in
# docs/performance.md. A copying send: libzmq has the bytes before it returns.
_zmq_send = zmq.backend.Socket.send
_NOBLOCK = int(zmq.NOBLOCK)     # plain ints: enum members cost a call each time they are used
_SNDMORE_NOBLOCK = int(zmq.SNDMORE | zmq.DONTWAIT)
_BATCH = 64                    # messages a subscriber drains per receive burst (bounded memory)
_DRAIN_EVERY = 256             # read XPUB subscription notices every N sends (cheap, bounded queue)
_LOOK_NS = 1_000_000           # ... and look whether any wait at most once a millisecond
_DRAIN_MAX = 64                # subscription notices per drain(): libzmq reads a peer only as fast as we
#                                drain, so a flood is throttled by TCP instead of burning a core
_SEND_BUF = 1024               # the send buffer's first size: a frame is ~600 bytes
_SUB_RCVHWM = 16               # subscription notices queued per peer (see Publisher.__init__)
_DRAIN_BUDGET_NS = 3_000_000   # ... and at most ~3 ms of work per drain() (~10 us each)
# a subscription that can match some topic "<stream>/<channel>": a prefix of one
_SUB_RE = re.compile(rb"[A-Za-z0-9_.-]{0,64}(/(f(r(a(m(e)?)?)?)?|e(v(e(n(t)?)?)?)?|a(u(d(i(o)?)?)?)?)?)?")


def load_keypair(path: str | Path) -> tuple[bytes, bytes]:
    """``(public, secret)`` z85 keys from a ``.key_secret`` certificate (``fapstream keys``)."""
    return load_key(path), load_key(path, secret=True)


def load_key(value: str | bytes | Path, *, secret: bool = False) -> bytes:
    """A CurveZMQ key from a z85 string or a certificate file (``zmq.auth`` format).

    Parameters
    ----------
    value : 40-character z85 key, or a path to a ``.key``/``.key_secret`` file.
    secret : return the secret key of the file (it must contain one).
    """
    if isinstance(value, bytes):
        value = value.decode("ascii")
    text = str(value)
    if len(text) == 40 and not Path(text).exists():
        return text.encode("ascii")
    import zmq.auth

    try:
        public, secret_key = zmq.auth.load_certificate(text)
    except (OSError, ValueError) as e:
        raise TransportError(f"{text}: not a CurveZMQ certificate: {e}") from e
    if secret:
        if secret_key is None:
            raise TransportError(f"{text}: certificate has no secret key")
        return secret_key
    return public


class Publisher:
    """The data socket of a producer: bind, send typed messages or raw bytes.

    Parameters
    ----------
    endpoint : where to bind (default ``fapstream.protocol.DEFAULT_DATA_ENDPOINT``, loopback).
    hwm : send high-water mark in messages per subscriber; beyond it that
        subscriber misses messages (counted here and as its seq gaps), never
        queued without bound, never delaying the other subscribers.
    curve_secret_key : this server's CurveZMQ secret key (z85 bytes) to require encryption.
    context : a ``zmq.Context`` to share (default: the process-wide instance).
    """

    def __init__(self, endpoint: str = DEFAULT_DATA_ENDPOINT, *, hwm: int = DEFAULT_HWM,
                 curve_secret_key: bytes | None = None, context: zmq.Context[Any] | None = None,
                 bind: bool = True, streams: Iterable[str] | None = None,
                 max_subscriptions: int = MAX_SUBSCRIPTIONS, zap_domain: str | None = None) -> None:
        if hwm <= 0:
            raise ValueError(f"hwm must be a positive number of messages, got {hwm} "
                             "(0 would mean unbounded queues)")
        self.endpoint = endpoint
        self.dropped = 0
        self.sent = 0
        self.new_subscriptions = 0   # subscriptions applied since the caller last reset it
        self.refused_subscriptions = 0
        self._streams = None if streams is None else {s.encode() for s in streams}
        self._max_subscriptions = max_subscriptions
        self._applied: set[bytes] = set()
        self._enc = Encoder()
        self._encode_into = msgspec.msgpack.Encoder().encode_into
        self._buf = bytearray(_SEND_BUF)
        self._topics: dict[tuple[Any, str], bytes] = {}  # (stream, channel) or (message type, stream)
        self._closed = True
        self._n_since_drain = 0
        self._last_look_ns = 0   # when send last looked for subscription notices (monotonic ns)
        ctx = context or zmq.Context.instance()
        self._sock = ctx.socket(zmq.XPUB)
        try:
            self._sock.linger = 0
            self._sock.sndhwm = hwm
            # subscriptions queued per peer before libzmq stops reading that peer: an honest
            # subscriber sends a handful; a small pipe keeps libzmq's own loop over a flood short
            self._sock.rcvhwm = _SUB_RCVHWM
            self._sock.setsockopt(zmq.XPUB_NODROP, 1)   # EAGAIN instead of a silent drop: we count it
            # peers send only subscriptions here: a larger frame disconnects that peer (issue 14 #1)
            # (CurveZMQ's INITIATE command counts too and is ~300 B: with Curve the limit is
            # CURVE_HANDSHAKE_MAX; the subscription filter below still refuses anything over 71 B)
            self._sock.setsockopt(zmq.MAXMSGSIZE, MAX_SUBSCRIPTION if curve_secret_key is None
                                  else CURVE_HANDSHAKE_MAX)
            # we apply each subscription ourselves (drain), so one that can match no topic of
            # ours costs nothing and the table stays bounded
            self._sock.setsockopt(zmq.XPUB_MANUAL, 1)
            if curve_secret_key is not None:
                self._sock.curve_server = True
                self._sock.curve_secretkey = curve_secret_key
            if zap_domain is not None:
                self._sock.zap_domain = zap_domain.encode()
            if bind:
                self._sock.bind(endpoint)
                self.endpoint = self._sock.getsockopt_string(zmq.LAST_ENDPOINT)
            else:
                self._sock.connect(endpoint)
        except zmq.ZMQError as e:
            self._sock.close(0)
            raise TransportError(f"cannot {'bind' if bind else 'connect'} publisher to {endpoint}: {e}") from e
        self._closed = False

    # -- sending --
    def topic_for(self, stream: str, channel: str) -> bytes:
        key = (stream, channel)
        t = self._topics.get(key)
        if t is None:
            t = self._topics[key] = topic(stream, channel)
        return t

    def send(self, msg: Any) -> bool:
        """Encode and send one wire message; False (and ``dropped`` += 1) if a subscriber missed it.

        The encoder refuses a message over the 64 KiB data limit (``ValueError``).
        The message is encoded into one reused buffer (libzmq copies it on send), by
        msgspec's encoder itself: no bytes object and one Python call less per message.
        """
        buf = self._buf
        self._encode_into(msg, buf)
        if len(buf) > MAX_DATA_MESSAGE:
            self._buf = bytearray(_SEND_BUF)   # do not keep the oversized buffer
            self._enc.encode(msg)   # raises the size error (data messages' limit)
        t = self._topics.get((type(msg), msg.stream)) or self._topic_of(msg)  # one dict lookup a message
        if self._closed:
            raise TransportError("publisher is closed")
        return self._send_parts(t, buf)

    def _topic_of(self, msg: Any) -> bytes:
        """The topic of *msg*, remembered by (message type, stream) for ``send``."""
        t = self._topics[(type(msg), msg.stream)] = self.topic_for(msg.stream, channel_of(msg))
        return t

    def prepare(self, msg: Any) -> tuple[bytes, bytes]:
        """``(topic, payload)`` of *msg* as ``send`` would send it, sending nothing: a paced
        sender encodes the next frame ahead of its due time and sends it then with
        ``send_prepared``. Refuses a message over the data limit (``ValueError``)."""
        payload = self._enc.encode(msg)
        return self._topics.get((type(msg), msg.stream)) or self._topic_of(msg), payload

    def send_prepared(self, topic_bytes: bytes, payload: bytes) -> bool:
        """Send what ``prepare`` returned (its checks are done); as ``send``."""
        if self._closed:
            raise TransportError("publisher is closed")
        return self._send_parts(topic_bytes, payload)

    def send_raw(self, topic_bytes: bytes, payload: bytes) -> bool:
        """Send pre-encoded bytes unchanged (replay); False when some subscriber missed it.

        ``XPUB_NODROP`` makes libzmq refuse the message when *any* subscriber's pipe
        is full. That refusal is counted in ``dropped`` and the message is sent again
        with NODROP off for this one send, so libzmq skips just the full pipes: the
        stalled subscriber misses it (and counts the seq gap), the others do not
        (see ``docs/protocol.md`` §1). ``dropped`` thus counts *overflow events*: libzmq
        then skips the full pipe until its reader catches up to half the high-water
        mark, so one event stands for a run of messages that subscriber misses (its
        own ``seq`` gaps give their number; the publisher cannot see it).
        """
        if self._closed:
            raise TransportError("publisher is closed")
        if len(payload) > MAX_DATA_MESSAGE:  # a subscriber would drop its connection over it
            raise ValueError(f"payload of {len(payload)} bytes exceeds the {MAX_DATA_MESSAGE}-byte data limit")
        return self._send_parts(topic_bytes, payload)

    def _send_parts(self, topic_bytes: bytes, payload: bytes | bytearray) -> bool:
        """``send_raw`` once its checks passed: the two parts, with the look for notices."""
        sock = self._sock
        # a look for notices costs a zmq call (~1 us, a quarter of a send): at most one
        # every _LOOK_NS (a subscription that arrived earlier is applied before this send),
        # a drain at least every _DRAIN_EVERY sends; the producer drains on every tick
        now = time.monotonic_ns()
        if self._n_since_drain >= _DRAIN_EVERY:
            self.drain()
        elif now - self._last_look_ns >= _LOOK_NS:
            self._last_look_ns = now
            if self.pending_notices():
                self.drain()
        complete = True
        try:
            _zmq_send(sock, topic_bytes, _SNDMORE_NOBLOCK)
        except zmq.Again:
            self.dropped += 1
            complete = False
            sock.setsockopt(zmq.XPUB_NODROP, 0)
            try:
                _zmq_send(sock, topic_bytes, _SNDMORE_NOBLOCK)  # cannot block: full pipes are skipped
            finally:
                sock.setsockopt(zmq.XPUB_NODROP, 1)
        # the first frame passed the HWM check: libzmq keeps a multipart message whole
        _zmq_send(sock, payload, _NOBLOCK)
        self.sent += 1
        self._n_since_drain += 1
        return complete

    def drain(self, limit: int = _DRAIN_MAX) -> int:
        """Read and apply pending subscription notices (XPUB); returns how many were read.

        At most *limit* per call, so a flood of subscriptions is worked off a bounded
        batch at a time. A subscription is applied only when it is a prefix of a topic
        this publisher can send (``<stream>/<channel>``, of *streams* when given) and
        the table of distinct prefixes is below ``max_subscriptions``; every other one
        is counted in ``refused_subscriptions`` and costs nothing more.
        """
        self._n_since_drain = 0
        self._last_look_ns = time.monotonic_ns()
        sock = self._sock
        applied = self._applied
        n = 0
        deadline = time.perf_counter_ns() + _DRAIN_BUDGET_NS
        while n < limit:
            try:
                note = sock.recv(_NOBLOCK)
            except zmq.Again:
                break
            n += 1
            if not note:
                continue
            kind, prefix = note[0], note[1:]
            if kind == 1:
                if prefix in applied or self._accept(prefix):
                    sock.setsockopt(zmq.SUBSCRIBE, prefix)   # for the peer that sent it
                    self.new_subscriptions += 1
                else:
                    self.refused_subscriptions += 1
            elif kind == 0 and prefix in applied:
                sock.setsockopt(zmq.UNSUBSCRIBE, prefix)
            if not n & 15 and time.perf_counter_ns() > deadline:
                break
        return n

    def pending_notices(self) -> bool:
        """True when subscription notices wait to be drained (one look at the socket)."""
        return bool(self._sock.getsockopt(zmq.EVENTS) & zmq.POLLIN)

    def _accept(self, prefix: bytes) -> bool:
        if not _SUB_RE.fullmatch(prefix):
            return False
        if self._streams is not None:
            head = prefix.partition(b"/")
            if head[1]:
                if head[0] not in self._streams:
                    return False
            elif not any(s.startswith(prefix) for s in self._streams):
                return False
        if prefix not in self._applied:
            if len(self._applied) >= self._max_subscriptions:
                return False
            self._applied.add(prefix)
        return True

    def wait_for_subscriber(self, timeout_ms: int = 2000) -> bool:
        """Block until a subscription arrives (avoids the slow-joiner loss in tests)."""
        if self._sock.poll(timeout_ms, zmq.POLLIN):
            self.drain()
            return True
        return False

    # -- lifecycle --
    @property
    def closed(self) -> bool:
        return self._closed

    def close(self, linger_ms: int = 500) -> None:
        """Close the socket, first giving queued messages up to *linger_ms* to leave.

        A replay or a shutdown ``end`` must not vanish with the socket (linger 0
        discards what is still queued), and a gone subscriber must not hold the
        process (hence a bound, not libzmq's default of forever).
        """
        if not self._closed:
            self._closed = True
            self._sock.close(linger_ms)

    def __enter__(self) -> Publisher:
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()

    def __repr__(self) -> str:
        state = "closed" if self._closed else "open"
        return f"<Publisher {self.endpoint} {state} sent={self.sent} dropped={self.dropped}>"


def neutral_frame(stream: str, *, utt: int = 0, seq: int = 0, t_ns: int = 0, pts_ns: int = 0,
                  wall_ns: int = 0, n_tongue: int = 0) -> Frame:
    """A frame that drives nothing: every FAP undriven, so a consumer shows its rest face."""
    return Frame(v=1, stream=stream, utt=utt, seq=seq, t_ns=t_ns, pts_ns=pts_ns, wall_ns=wall_ns,
                 fap=bytes(FAP_BYTES), mask=bytes(MASK_BYTES), viseme=[0, 0, 0],
                 expression=[0, 0, 0, 0], tongue=[0.0] * n_tongue)


class SubscriberCore:
    """What a subscriber does with a received message, shared by the sync and asyncio classes.

    Decodes by topic channel, tracks ``seq`` gaps per channel (a new
    ``hello.session`` resets them: a restart, not a gap), counts malformed
    payloads, and watches the silence that declares the producer lost.
    """

    def __init__(self, stream: str, *, strict: bool, lost_after_ns: int,
                 clock: Callable[[], int]) -> None:
        if not STREAM_RE.fullmatch(stream):
            raise ValueError(f"stream name {stream!r} must match [A-Za-z0-9_.-]{{1,64}}")
        self.stream = stream
        self.strict = strict
        self.lost_after_ns = lost_after_ns
        self.clock = clock
        self.dropped = 0
        self.malformed = 0
        self.received = 0
        self.discontinuities = 0     # seq jumps too large (or backwards) to be missed messages
        self.unknown_session = 0     # frames/audio dropped while waiting for a new session's hello
        self.lost = False
        self._need_hello = False     # after a reconnect: whose session is this? wait for its hello
        self.heard = False  # silence only counts once a producer was heard: none yet, none lost
        self.hello: Hello | None = None
        self._next_seq: dict[str, int] = {}
        self._last_ns = clock()
        self._last_frame: Frame | None = None
        self._pending: list[Any] = []
        self._routes: dict[bytes, tuple[Any, ...]] = {}  # topic -> (channel, decoder), () for other streams
        self._frame_topic = topic(stream, "frame")

    def touch(self) -> int:
        """Note that a message arrived (resets the silence); returns the receive time in ns."""
        self.received += 1
        return self.heard_now()

    def heard_now(self) -> int:
        """The producer was heard now (resets the silence; ``touch`` without the count, for
        a batch whose messages are counted one by one); returns the time in ns."""
        now = self._last_ns = self.clock()
        self.lost = False
        self.heard = True
        return now

    def on_raw(self, parts: list[Any]) -> Any | None:
        """One received multipart message -> a typed message, or None when skipped."""
        if len(parts) != 2:
            self.touch()
            self._bad(DecodeError(f"expected 2 frames [topic, payload], got {len(parts)}"))
            return None
        return self.on_message(parts[0], parts[1])

    def on_message(self, raw_topic: bytes, payload: bytes | memoryview) -> Any | None:
        """A received ``[topic, payload]`` -> a typed message, or None when skipped.

        *payload* may be a memoryview of the received frame: nothing keeps it.
        """
        self._last_ns = self.clock()
        self.lost = False
        self.heard = True
        self.received += 1
        route = self._routes.get(raw_topic)
        try:
            if route is None:
                stream, channel = split_topic(raw_topic)
                # prefix match of another stream cannot happen ("s/" vs "sx/"), but stay exact
                # the receive decoder skips the stream pattern: the comparison below refuses
                # any stream but ours, whose name was validated
                route = (channel, receive_decoder_for_topic(raw_topic)) if stream == self.stream else ()
                if len(self._routes) < 64:  # a few topics per stream; never grow without bound
                    self._routes[raw_topic] = route
            if not route:
                return None
            channel, decoder = route
            msg = decoder.decode(payload)
            if msg.stream != self.stream:
                raise DecodeError(f"$.stream: {msg.stream!r} does not match topic stream {self.stream!r}")
        except DecodeError as e:
            self._bad(e)
            return None
        if channel == "event":
            if isinstance(msg, Hello):
                if self.hello is not None and msg.session != self.hello.session:
                    self._next_seq.clear()  # producer restarted: seq starts again
                self.hello = msg
                self._need_hello = False
            return msg
        if not self._sequence(channel, msg):
            return None
        if channel == "frame":
            self._last_frame = msg
        return msg

    def _sequence(self, channel: str, msg: Any) -> bool:
        """Session and seq rules for a frame or audio chunk; False drops it.

        After a reconnect the sender may be a restarted producer with other
        parameters: its frames are dropped (``unknown_session``) until its hello.
        A gap counts its missing messages in ``dropped``; a jump beyond
        ``MAX_SEQ_JUMP`` or backwards is a reset or a forgery, counted once in
        ``discontinuities`` (a forged seq 2**64-1 must not add 1.8e19 drops).
        """
        if self._need_hello:
            self.unknown_session += 1
            return False
        expect = self._next_seq.get(channel)
        if expect is not None and msg.seq != expect:
            gap = msg.seq - expect
            if 0 < gap <= MAX_SEQ_JUMP:
                self.dropped += gap
            else:
                self.discontinuities += 1
        self._next_seq[channel] = msg.seq + 1
        return True

    def on_reconnect(self) -> None:
        """The connection was re-made: frames wait for a hello, seq tracking starts again."""
        self._need_hello = True
        self._next_seq.clear()

    def _bad(self, error: DecodeError) -> None:
        """Count a malformed message; raise it when strict."""
        self.malformed += 1
        if self.strict:
            raise error

    def wait_ns(self) -> int:
        """How long until the producer counts as lost (0 when already; the full period when
        already reported or when no producer was heard yet)."""
        if self.lost or not self.heard:
            return self.lost_after_ns
        return max(0, self._last_ns + self.lost_after_ns - self.clock())

    def pop_pending(self) -> Any | None:
        """The neutral frame queued behind a ``Lost``, once."""
        return self._pending.pop(0) if self._pending else None

    def check_lost(self) -> Any | None:
        """``Lost`` when the silence since the last message passed ``lost_after_ns`` (a
        neutral frame follows it). Before any message nothing can be lost: a subscriber
        started ahead of its producer just waits."""
        if self.lost or not self.heard:
            return None
        silence_ns = self.clock() - self._last_ns
        if silence_ns < self.lost_after_ns:
            return None
        self.lost = True
        last = self._last_frame
        # one zero per tongue channel: from the hello, or (a late joiner) from the last frame
        n_tongue = (len(self.hello.tongue_names) if self.hello is not None
                    else len(last.tongue) if last is not None else 0)
        self._pending.append(neutral_frame(
            self.stream, utt=last.utt if last else 0, seq=last.seq if last else 0,
            t_ns=last.t_ns if last else 0, pts_ns=(last.pts_ns + silence_ns) if last else 0,
            wall_ns=time.time_ns(), n_tongue=n_tongue))
        return Lost(stream=self.stream, silence_ns=silence_ns)

    def stats(self) -> dict[str, Any]:
        return {"received": self.received, "dropped": self.dropped, "malformed": self.malformed,
                "lost": self.lost, "heard": self.heard, "discontinuities": self.discontinuities,
                "unknown_session": self.unknown_session}


class Subscriber:
    """Receive one stream: an iterator of typed wire messages (plus local ``Lost`` events).

    Parameters
    ----------
    endpoint : the producer's data socket (default ``fapstream.protocol.DEFAULT_DATA_ENDPOINT``).
    stream : stream name; subscribes to ``"<stream>/"``.
    channels : which channels to receive (default all: frame, event, audio).
    timeout_ms : receive timeout of the iterator in ms: iteration ends when that
        long passes without a message (a local ``Lost`` counts as one; None: never).
    strict : raise ``DecodeError`` on a malformed payload instead of counting and skipping it.
    lost_after_ns : silence (on *clock*) after which the producer counts as lost.
    clock : monotonic clock in ns (injected for tests).
    curve_server_key : the producer's CurveZMQ public key (z85) when it requires encryption.
    curve_key : this client's ``(public, secret)`` Curve keys, for a producer that admits
        only allow-listed keys (``load_keypair``); default a throw-away pair.
    max_msg_size : ``ZMQ_MAXMSGSIZE`` in bytes (64 KiB per DESIGN §6; a larger peer is disconnected).
    """

    def __init__(self, endpoint: str = DEFAULT_DATA_ENDPOINT, stream: str = "default", *,
                 channels: tuple[str, ...] = CHANNELS, timeout_ms: int | None = None,
                 strict: bool = False, lost_after_ns: int = LOST_AFTER_NS,
                 clock: Callable[[], int] = time.monotonic_ns,
                 curve_server_key: bytes | None = None, max_msg_size: int = MAX_DATA_MESSAGE,
                 context: zmq.Context[Any] | None = None, curve_key: tuple[bytes, bytes] | None = None) -> None:
        self.endpoint = endpoint
        self.timeout_ms = timeout_ms
        self._core = SubscriberCore(stream, strict=strict, lost_after_ns=lost_after_ns, clock=clock)
        self._ready: deque[Any] = deque()  # drained and decoded, not yet returned (see _drain)
        self._error: DecodeError | None = None  # strict: raised once the messages before it are out
        self._closed = True
        self.recoveries = 0   # times the socket was re-created after libzmq dropped the connection
        self._ctx = context or zmq.Context.instance()
        self._sock_args = (endpoint, stream, channels, curve_server_key, max_msg_size, curve_key)
        self._sock = _make_sub(self._ctx, zmq.Socket, *self._sock_args)
        self._fits = 0 <= max_msg_size <= MAX_DATA_MESSAGE
        self._watch()
        self._closed = False

    # counters (read-only views of the shared core)
    stream = property(lambda self: self._core.stream)
    dropped = property(lambda self: self._core.dropped, doc="messages missing from seq gaps")
    malformed = property(lambda self: self._core.malformed, doc="payloads that did not decode")
    received = property(lambda self: self._core.received)
    hello = property(lambda self: self._core.hello, doc="the last Hello received")

    def stats(self) -> dict[str, Any]:
        return {**self._core.stats(), "recoveries": self.recoveries}

    # -- recovery (issue 14 #2): libzmq drops a connection that sent a message over
    # max_msg_size and never re-makes it, even to a restarted producer; the monitor
    # sees the disconnect and the socket is re-created (counted in ``recoveries``) --
    def _watch(self) -> None:
        self._mon = self._sock.get_monitor_socket(zmq.EVENT_DISCONNECTED)
        self._poller = zmq.Poller()
        self._poller.register(self._sock, zmq.POLLIN)
        self._poller.register(self._mon, zmq.POLLIN)

    def _unwatch(self) -> None:
        try:
            self._sock.disable_monitor()
        except zmq.ZMQError:  # pragma: no cover - already gone
            pass
        self._mon.close(0)

    def _wait(self, timeout_ms: int) -> bool:
        """Wait up to *timeout_ms* for a message: True when one is waiting.

        Waiting messages are read before a disconnect is handled. A disconnect
        re-creates the socket and returns False, so the caller's deadline
        and lost checks still run: a peer that the producer refuses over and over (an
        unknown Curve key: handshake, ZAP refusal, disconnect, every reconnect interval)
        must not keep ``recv(timeout_ms=...)`` from ever timing out.
        """
        events = dict(self._poller.poll(timeout_ms))
        if self._sock in events:
            # messages first: what a closing producer sent last (its shutdown 'end') is
            # queued before the disconnect, and re-creating the socket would discard it
            return True
        if self._mon in events:
            self._recover()
        return False  # after a recovery the caller looks again (on the new socket) after its checks

    def _recover(self) -> None:
        disconnected = False
        while self._mon.poll(0):
            parts = self._mon.recv_multipart()
            disconnected = disconnected or (len(parts) == 2 and len(parts[0]) >= 2
                                            and int.from_bytes(parts[0][:2], "little") == zmq.EVENT_DISCONNECTED)
        if not disconnected:
            return
        self._unwatch()
        self._sock.close(0)
        self._sock = _make_sub(self._ctx, zmq.Socket, *self._sock_args)
        self._watch()
        self.recoveries += 1
        self._core.on_reconnect()
    def recv_raw(self, timeout_ms: int | None = None) -> tuple[int, bytes, bytes] | None:
        """One message undecoded: ``(recv_ns, topic, payload)`` or None on timeout (for recording)."""
        if self._closed:
            raise TransportError("subscriber is closed")
        if timeout_ms is not None and not self._wait(timeout_ms):
            return None
        try:
            parts = self._sock.recv_multipart(zmq.NOBLOCK if timeout_ms is not None else 0)
        except zmq.Again:  # the socket was just re-created: nothing yet
            return None
        recv_ns = self._core.touch()
        if len(parts) != 2:
            self._core.malformed += 1
            return None
        return recv_ns, parts[0], parts[1]

    def recv(self, timeout_ms: int | None = None) -> Any | None:
        """The next message, or None when *timeout_ms* passes without one.

        A ``Lost`` event (and the neutral frame after it) counts as a message.
        """
        if self._closed:
            raise TransportError("subscriber is closed")
        ready = self._ready
        if ready:
            return ready.popleft()
        if self._error is not None:
            error, self._error = self._error, None
            raise error
        core = self._core
        deadline = None if timeout_ms is None else time.monotonic_ns() + timeout_ms * 1_000_000
        wait_ms = 0  # look at what is queued before judging silence: a backlog is not silence
        pending = core._pending
        limit = _BATCH
        while True:
            if pending:
                return pending.pop(0)
            if self._drain(limit):   # reads self._sock: re-created by _recover after a dropped connection
                return ready.popleft()
            limit = _BATCH
            if wait_ms and self._wait(wait_ms):
                # just woken: hand the first message over as soon as it is decoded, and leave
                # the rest of a burst to the next call. After a sleep every line runs cold on
                # this VM, and the recv that would find the queue empty (zmq.Again) cost
                # ~55 us p50 of a frame's latency at 60 fps (docs/performance.md)
                limit = 1
                continue
            local = core.check_lost()
            if local is not None:
                return local
            wait_ms = -(-core.wait_ns() // 1_000_000)  # ceil: never wake before the deadline
            if deadline is not None:
                left_ns = deadline - time.monotonic_ns()
                if left_ns <= 0:
                    return None
                wait_ms = min(wait_ms, -(-left_ns // 1_000_000))

    def _drain(self, limit: int = _BATCH) -> int:
        """Receive and decode what is queued, up to *limit* messages, without blocking.

        One tight loop instead of one ``recv`` round per message (measured in
        ``docs/performance.md``). Frames are not copied: a ``zmq.Frame`` says ``more``
        itself and the payload is decoded straight from its buffer. Every message is
        decoded (and a malformed one counted) here, before ``recv`` returns any of
        them. Returns how many are ready; in strict mode a ``DecodeError`` waits in
        ``_error`` until the messages before it are returned.

        A frame on this stream's frame topic takes the fast path written out in the
        loop: the receive decoder, the stream comparison and the seq rule, with the
        counts and the silence clock kept once per batch. A payload the fast decoder
        refuses, another stream's name in it, or a wait for a hello after a reconnect
        goes through ``SubscriberCore.on_message``, so counting and errors are the same
        (``tests/test_transport_receive.py``); gaps are counted by the same ``_sequence``.
        """
        ready = self._ready
        sock_recv = self._sock.recv
        core = self._core
        frame_topic, stream, next_seq = core._frame_topic, core.stream, core._next_seq
        fits = self._fits   # the socket's size limit already keeps payloads within the decoder's
        # the fast path's state in locals, written back to the core before anything else
        # runs (the general path, the end of the batch): the frame seq expected next, the
        # last frame, whether frames wait for a hello, and the fast path's receive count
        expect = next_seq.get("frame")
        need_hello = core._need_hello
        last = None
        got = slow = 0
        try:
            for _ in range(limit):
                try:
                    first = sock_recv(_NOBLOCK, copy=False)
                except zmq.Again:
                    break
                got += 1
                second = None
                if first.more:
                    second = sock_recv(copy=False)  # the parts of a message arrive together
                    if (not second.more and not need_hello and first.bytes == frame_topic
                            and (fits or len(second) <= MAX_DATA_MESSAGE)):
                        try:
                            msg = decode_frame_fast(second)   # (a zmq.Frame is a buffer)
                        except FAST_DECODE_ERRORS:
                            pass
                        else:
                            if msg.stream == stream:
                                seq = msg.seq
                                if seq != expect:   # a first frame, a gap, a jump
                                    if expect is not None:
                                        next_seq["frame"] = expect
                                    core._sequence("frame", msg)
                                expect = seq + 1
                                last = msg
                                ready.append(msg)
                                continue
                # the general path: counts the message itself and says what is wrong with it
                slow += 1
                if expect is not None:
                    next_seq["frame"] = expect
                if last is not None:
                    core._last_frame, last = last, None
                if second is None:
                    msg = core.on_raw([first.bytes])
                elif second.more:
                    msg = read_message(self._sock, core, first, second)
                else:
                    msg = core.on_message(first.bytes, second.buffer)
                expect = next_seq.get("frame")
                need_hello = core._need_hello
                if msg is not None:
                    ready.append(msg)
        except DecodeError as e:  # strict mode only
            if not ready:
                raise
            self._error = e
        finally:
            if expect is not None:
                next_seq["frame"] = expect
            if last is not None:
                core._last_frame = last
            if got:   # the silence clock: once per batch (every message of it arrived by now)
                core.received += got - slow
                core.heard_now()
        return len(ready)

    def __iter__(self) -> Iterator[Any]:
        while not self._closed:
            msg = self.recv(self.timeout_ms)
            if msg is None:
                return
            yield msg

    # -- lifecycle --
    @property
    def closed(self) -> bool:
        return self._closed

    def close(self) -> None:
        if not self._closed:
            self._closed = True
            self._unwatch()
            self._sock.close(0)

    def __enter__(self) -> Subscriber:
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()

    def __repr__(self) -> str:
        c = self._core
        state = "closed" if self._closed else "open"
        return (f"<Subscriber {self.endpoint} stream={c.stream!r} {state} received={c.received} "
                f"dropped={c.dropped} malformed={c.malformed}>")


def read_message(sock: zmq.Socket[Any], core: SubscriberCore, first: zmq.Frame,
                 second: zmq.Frame | None = None) -> Any | None:
    """The rest of a message whose first frame *first* was received with ``copy=False``.

    Frames are not copied: a ``zmq.Frame`` says ``more`` itself (no getsockopt
    round trip) and the payload is decoded straight from its buffer (msgspec
    copies what it keeps). Measured on tcp loopback, 586-byte frames: 1.6 us
    per [topic, payload] against 2.1 us for two copying ``recv()`` calls with
    ``getsockopt(RCVMORE)`` after each. The parts of a message arrive together,
    so the blocking ``recv`` of a further part never waits.
    """
    raw_topic = first.bytes
    if not first.more:
        return core.on_raw([raw_topic])
    recv = sock.recv
    if second is None:
        second = recv(copy=False)
    if second.more:  # more than two frames: read them all, count one malformed message
        parts = [raw_topic, second.bytes]
        part = second
        while part.more:
            part = recv(copy=False)
            parts.append(part.bytes)
        return core.on_raw(parts)
    return core.on_message(raw_topic, second.buffer)


def _make_sub(ctx: Any, socket_class: type, endpoint: str, stream: str, channels: tuple[str, ...],
              curve_server_key: bytes | None, max_msg_size: int,
              curve_key: tuple[bytes, bytes] | None = None) -> Any:
    for ch in channels:
        if ch not in CHANNELS:
            raise ValueError(f"channel {ch!r} must be one of {CHANNELS}")
    sock = ctx.socket(zmq.SUB, socket_class=socket_class)
    try:
        sock.linger = 0
        sock.setsockopt(zmq.MAXMSGSIZE, max_msg_size)
        sock.rcvhwm = DEFAULT_HWM
        if curve_server_key is not None:
            # the client's own certificate (an allow-listed key), else a throw-away pair
            public, secret = curve_key if curve_key is not None else zmq.curve_keypair()
            sock.curve_serverkey = curve_server_key
            sock.curve_publickey = public
            sock.curve_secretkey = secret
        if set(channels) == set(CHANNELS):
            sock.setsockopt(zmq.SUBSCRIBE, f"{stream}/".encode())
        else:
            for ch in channels:
                sock.setsockopt(zmq.SUBSCRIBE, topic(stream, ch))
        sock.connect(endpoint)
    except zmq.ZMQError as e:
        sock.close(0)
        raise TransportError(f"cannot connect subscriber to {endpoint}: {e}") from e
    return sock
