"""Shared pieces of the streaming tests: a manual clock and a test tone.

Every producer test uses the real ``fapstream.synth.synthesize``; time is a
``ManualClock`` whose ``sleep`` advances it, so pacing is asserted exactly.
"""
from __future__ import annotations

import numpy as np

from fapstream.utterance import AudioClip


class ManualClock:
    """A monotonic clock in ns that moves only when told (``sleep`` advances it)."""

    def __init__(self, start_ns: int = 1_000_000_000) -> None:
        self.now_ns = start_ns

    def __call__(self) -> int:
        return self.now_ns

    def advance(self, ns: int) -> None:
        self.now_ns += int(ns)

    def sleep(self, seconds: float) -> None:
        self.now_ns += max(1, int(round(seconds * 1e9)))


def tone(duration_ns: int, rate: int = 16000, channels: int = 1) -> AudioClip:
    n = rate * duration_ns // 1_000_000_000
    t = np.arange(n) / rate
    x = (3000 * np.sin(2 * np.pi * 220 * t)).astype(np.int16)
    return AudioClip(x if channels == 1 else np.repeat(x[:, None], channels, axis=1), rate)


def wait_until(predicate, *, timeout_s: float = 30.0, interval_s: float = 0.02, what: str = "the condition"):
    """Poll *predicate* until it returns something truthy (returned) or *timeout_s* passes
    (``AssertionError`` naming *what*): the deadline replaces a "let it join" sleep."""
    import time

    deadline = time.monotonic() + timeout_s
    while True:
        result = predicate()
        if result:
            return result
        if time.monotonic() >= deadline:
            raise AssertionError(f"{what} did not happen within {timeout_s:g} s")
        time.sleep(interval_s)


def wait_for_topics(pub, topics, *, timeout_s: float = 30.0) -> None:
    """Let a ``Publisher`` apply its subscription notices until every topic in *topics* is covered by
    an applied prefix: from then on PUB delivers them (no slow-joiner loss, no guessed sleep).

    The publisher's XPUB is manual (``XPUB_MANUAL``): a subscription takes effect only when
    ``Publisher.drain`` applies it, so the notices must go through ``drain``, never be read here.
    """
    import time

    import zmq

    deadline = time.monotonic() + timeout_s
    while not all(any(t.startswith(p) for p in pub._applied) for t in topics):
        left_ms = int((deadline - time.monotonic()) * 1000)
        if left_ms <= 0:
            raise AssertionError(f"no subscription for {topics} within {timeout_s:g} s (have {pub._applied})")
        if pub._sock.poll(min(left_ms, 200), zmq.POLLIN):
            pub.drain()


class ProducerRig:
    """A producer (no control socket) on a manual clock and a subscriber that collects what
    it sent: ``log`` holds (clock when received, message). ``run_until`` steps the producer,
    jumping the clock to each due time (plus, with *rng*, a late wake-up of up to
    *jitter_ns*). Extra keyword arguments go to ``Producer`` (``idle``, ``seed``, ``engine``)."""

    def __init__(self, port: int, fps: float = 25, lead_ns: int = 100_000_000, **producer_kw: object):
        from fapstream.producer import Producer
        from fapstream.synth import synthesize
        from fapstream.transport import Subscriber

        self.clock = ManualClock()
        self.p = Producer(f"tcp://127.0.0.1:{port}", None, synthesize=synthesize, clock=self.clock,
                          sleep=self.clock.sleep, fps=fps, lead_ns=lead_ns, wall_clock=lambda: 42,
                          **producer_kw)  # type: ignore[arg-type]
        self.sub = Subscriber(self.p.pub_endpoint, stream="default", clock=self.clock)
        assert self.p.publisher.wait_for_subscriber(5000)
        self.log: list[tuple[int, object]] = []

    def run_until(self, t_ns: int, jitter_ns: int = 0, rng: object = None) -> None:
        while True:
            due = self.p.step()
            self._collect()
            nxt = max(due, self.clock.now_ns + 1)
            if rng is not None and jitter_ns:
                nxt += int(rng.integers(0, jitter_ns))  # type: ignore[attr-defined]
            if nxt > t_ns:
                self.clock.now_ns = t_ns
                self.p.step()
                self._collect()
                return
            self.clock.now_ns = nxt

    def _collect(self) -> None:
        # the subscriber sees messages with ~no delay; stamp them with the producer's clock
        while (m := self.sub.recv(timeout_ms=5 if self.p.publisher.sent > len(self.log) else 0)) is not None:
            self.log.append((self.clock.now_ns, m))
            if self.p.publisher.sent <= len(self.log):
                break

    def messages(self, kind: type | None = None) -> list:
        return [m for _, m in self.log if kind is None or isinstance(m, kind)]

    def close(self) -> None:
        self.sub.close()
        self.p.close()
