"""``FapFileConsumer``: write a live stream to a ``.fap`` file (private; see the package)."""
from __future__ import annotations

import os
from pathlib import Path
from typing import Any

from fapstream.errors import ConfigError

from ._fap import FapFile, FapRecord, WRITE_VERSION, empty_record, record_from_frame, write_fap

__all__ = ["FapFileConsumer"]


class FapFileConsumer:
    """A Consumer (DESIGN §2) that collects frames and writes a ``.fap`` file on ``close()``.

    Records are placed on the file's fps grid by ``pts_ns`` (relative to the first
    frame): a gap in the stream (between utterances, a dropped frame) becomes
    records with an all-zero mask, so the file keeps the stream's timing. Frames
    that arrive earlier than their slot are appended in arrival order.

    Parameters
    ----------
    path : where to write (registered as consumer "fapfile").
    fps : frames per second of the file; None takes ``hello.fps`` in ``open``.
    name : header name; default the file name without its extension.

    Examples
    --------
    >>> from fapstream.consumer import feed
    >>> with FapFileConsumer("out.fap") as c:               # doctest: +SKIP
    ...     feed(c, synthesize("Ahoj").messages())
    """

    def __init__(self, path: "str | os.PathLike[str]", fps: float | None = None,
                 name: str | None = None) -> None:
        if fps is not None and not (fps > 0):
            raise ConfigError(f"fps must be positive, got {fps!r}")
        self.path = Path(path)
        self.fps = None if fps is None else float(fps)
        self.name = name if name is not None else self.path.stem
        self.records: list[FapRecord] = []
        self._pts0: int | None = None
        self._closed = False

    # -- Consumer protocol ------------------------------------------------------------
    def open(self, hello: Any) -> None:
        if self.fps is None:
            self.fps = float(hello.fps)

    def apply(self, frame: Any) -> None:
        if self._closed:
            raise ValueError(f"{self!r} is closed")
        if self.fps is None:
            raise ConfigError("FapFileConsumer got a frame before open(hello) and has no fps")
        if self._pts0 is None:
            self._pts0 = frame.pts_ns
        slot = round((frame.pts_ns - self._pts0) * self.fps / 1e9)
        while len(self.records) < slot:
            self.records.append(empty_record(len(self.records)))
        self.records.append(record_from_frame(frame, len(self.records)))

    def on_event(self, event: Any) -> None:
        """Events carry nothing a ``.fap`` file can hold; gaps are filled from ``pts_ns``."""

    def close(self) -> None:
        """Write the file (once). Raises ``ConfigError`` when no fps is known."""
        if self._closed:
            return
        self._closed = True
        if self.fps is None:
            raise ConfigError(f"{self.path}: no hello received and no fps given; nothing written")
        write_fap(self.path, FapFile(WRITE_VERSION, self.name, self.fps, self.records,
                                     len(self.records)))

    # -- lifecycle ----------------------------------------------------------------------
    @property
    def closed(self) -> bool:
        return self._closed

    def __enter__(self) -> "FapFileConsumer":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def __repr__(self) -> str:
        state = "closed" if self._closed else "open"
        return f"FapFileConsumer({str(self.path)!r}, fps={self.fps}, records={len(self.records)}, {state})"
