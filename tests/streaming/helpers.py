"""Shared pieces of the streaming tests: a manual clock and a small real synthesis function.

``tiny_synth`` turns text (one 80 ms segment per character, spaces as short
pauses) or an ``Utterance`` into frames whose jaw FAP follows the vowels. It is
a real utterance -> frames function, small enough that pacing, queueing,
cancel and drop tests stay fast; the end-to-end tests use the real
``fapstream.synth.synthesize``.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fapstream.utterance import AudioClip, Utterance
from fapstream.wire import Frame, Segment, make_frame

SEG_NS = 80_000_000
VOWELS = set("aeiouyAEIOUY")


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


@dataclass
class TinyAnimation:
    utterance: Utterance
    frames: list[Frame]
    audio: AudioClip | None


def tiny_synth(what, lang="cs", fps=25, model="targets", engine="rules", rate=1.0):
    if isinstance(what, Utterance):
        utt = what
    else:
        if not isinstance(what, str) or not what.strip():
            raise ValueError("text must not be empty")
        segs = [Segment(phone="#" if ch == " " else ch, start_ns=i * SEG_NS, dur_ns=SEG_NS)
                for i, ch in enumerate(what)]
        utt = Utterance(lang=lang, segments=tuple(segs), text=what)
    period = round(1e9 / fps)
    n = max(1, -(-utt.duration_ns // period))
    frames = []
    for k in range(n):
        t = k * period
        seg = next((s for s in utt.segments if s.start_ns <= t < s.end_ns), utt.segments[-1])
        jaw = 400 if seg.phone in VOWELS else 50
        frames.append(make_frame(stream="default", utt=0, seq=k, t_ns=t, pts_ns=t, wall_ns=0,
                                 fap={3: jaw, 4: -jaw // 4, 5: jaw // 2}, driven=[3, 4, 5],
                                 tongue=[0.1 * (jaw > 100)] * 6, phone=seg.phone))
    return TinyAnimation(utt, frames, utt.audio)


def tone(duration_ns: int, rate: int = 16000, channels: int = 1) -> AudioClip:
    n = rate * duration_ns // 1_000_000_000
    t = np.arange(n) / rate
    x = (3000 * np.sin(2 * np.pi * 220 * t)).astype(np.int16)
    return AudioClip(x if channels == 1 else np.repeat(x[:, None], channels, axis=1), rate)
