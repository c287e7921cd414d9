"""``Utterance``: what every front end produces and the coarticulation consumes.

A sequence of ``Segment`` s (phone, start_ns, dur_ns in media time, the wire
type of DESIGN §3) plus the language they are read in, the text they came from
(``None`` for bring-your-own timing) and optionally the audio.

Phone symbols are read in the utterance's ``lang``: Czech uses the 46-symbol
single-character set (+ ``?`` glottal stop, ``G`` voiced ch), English upper-case
ARPAbet without stress digits; ``#``/``$`` are short/long pauses in both.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .wire import Segment

__all__ = ["Segment", "AudioClip", "Utterance", "PAUSES"]

PAUSES = frozenset({"#", "$"})


@dataclass(frozen=True)
class AudioClip:
    """PCM audio: ``samples`` int16, shape (n,) or (n, channels); ``rate`` in Hz."""

    samples: np.ndarray
    rate: int

    def __post_init__(self) -> None:
        if self.samples.dtype != np.int16:
            raise ValueError(f"audio samples must be int16, got {self.samples.dtype}")
        if self.rate <= 0:
            raise ValueError(f"audio rate must be positive, got {self.rate}")

    @property
    def channels(self) -> int:
        return 1 if self.samples.ndim == 1 else int(self.samples.shape[1])

    @property
    def duration_ns(self) -> int:
        return int(self.samples.shape[0]) * 1_000_000_000 // self.rate

    def pcm(self) -> bytes:
        """Interleaved s16le bytes."""
        return self.samples.astype("<i2", copy=False).tobytes()


@dataclass(frozen=True)
class Utterance:
    """A timed phone sequence in one language."""

    lang: str
    segments: tuple[Segment, ...]
    text: str | None = None
    audio: AudioClip | None = field(default=None, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "segments", tuple(self.segments))
        prev_end = 0
        for i, s in enumerate(self.segments):
            if s.start_ns < prev_end:
                raise ValueError(f"segment {i} ({s.phone!r}) starts at {s.start_ns} ns, before the "
                                 f"previous one ends ({prev_end} ns)")
            prev_end = s.end_ns

    @property
    def duration_ns(self) -> int:
        return self.segments[-1].end_ns if self.segments else 0

    @property
    def phones(self) -> list[str]:
        return [s.phone for s in self.segments]

    def __str__(self) -> str:
        return " ".join(self.phones)
