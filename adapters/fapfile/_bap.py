"""ASCII MPEG-4 ``.bap`` (body animation) files, read-only (private; see the package).

Same layout as ``.fap`` (``shared/reference/mpeg4.md`` §5.6): a header
``<version> <name> <fps> <nframes>``, then per frame a mask line and
``frame_no values…``, one integer per masked BAP. fapstream animates faces,
not bodies, so it reads ``.bap`` files (to inspect them, or to take a head nod
from one) but neither writes nor streams them.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from fapstream.errors import FileFormatError

from . import _text
from ._text import Source

__all__ = ["BapRecord", "BapFile", "read_bap", "BAP_COUNTS"]

# BAP version -> number of mask flags. 3.1: the 186 BAPs of MPEG-4 v2; 3.2 adds
# 110 extension BAPs (visage's encoder reads 296 flags for 3.2; VRENG reads 186 for
# both, which we do not follow: its own files are all 3.1).
BAP_COUNTS = {"3.1": 186, "3.2": 296}


@dataclass(eq=False)
class BapRecord:
    """One frame: ``frame_no`` as written, ``mask`` bool (n,), ``values`` int32 (n,),
    index = BAP number - 1, 0 where not masked. Rotations are in 1e-5 rad."""

    frame_no: int
    mask: np.ndarray
    values: np.ndarray

    @property
    def driven(self) -> tuple[int, ...]:
        return tuple(int(i) + 1 for i in np.flatnonzero(self.mask))

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, BapRecord):
            return NotImplemented
        return (self.frame_no == other.frame_no and np.array_equal(self.mask, other.mask)
                and np.array_equal(self.values, other.values))


@dataclass(eq=False)
class BapFile(_text.RecordFile):
    """A whole ``.bap`` file: ``version`` ("3.1"/"3.2"), ``name``, ``fps``, ``records``,
    ``header_frames``, and ``n_baps`` (186 or 296)."""

    version: str
    name: str
    fps: float
    records: list[BapRecord] = field(default_factory=list)
    header_frames: int = 0

    @property
    def n_baps(self) -> int:
        return BAP_COUNTS[self.version]

    def __repr__(self) -> str:
        return (f"BapFile(version={self.version!r}, name={self.name!r}, fps={self.fps:g}, "
                f"records={len(self.records)}, driven={len(self.driven())} BAPs)")


def read_bap(source: Source) -> BapFile:
    """Read an ASCII ``.bap`` file (versions 3.1 and 3.2).

    Raises
    ------
    FileFormatError naming the file and line (a ``.fap`` file, version 2.x, is
    refused with a pointer to ``read_fap``).
    """
    data, path = _text.load(source)
    header, it = _text.parse_header(data, path)
    n = BAP_COUNTS.get(header.version)
    if n is None:
        hint = "; it is a face animation (.fap) file: read it with read_fap" \
            if header.version.startswith("2") else ""
        raise FileFormatError(f"version {header.version!r} is not a .bap version (expected "
                              f"{' or '.join(BAP_COUNTS)}){hint}", path=path, line=header.line)
    raw = _text.parse_records(it, path=path, n_params=n, kind="BAP", widths={},
                              describe=lambda i: f"bap {i + 1}")
    records = [BapRecord(r.frame_no, r.mask, r.values.astype(np.int32)) for r in raw]
    _text.check_frame_count(header, len(records), path)
    return BapFile(header.version, header.name, header.fps, records, header.nframes)
