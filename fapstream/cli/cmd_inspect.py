"""``fapstream inspect``: summarise an MPEG-4 ``.fap`` file (also ``.bap`` and Xface ``.fdp``)."""
from __future__ import annotations

import argparse
import json
import math
import sys
import warnings

NAME = "inspect"
HELP = "summarise an MPEG-4 .fap file (version, fps, frames, duration, driven FAPs)"
ORDER = 60
DESCRIPTION = """\
Read an ASCII MPEG-4 .fap file and print its version, header name, fps, the
number of frame records, the duration (records / fps) and which FAPs it drives
(masked in any frame), with their names. Real-world quirks are accepted (CRLF,
TABs, # comments, Greta's 69 mask flags, FAP 1/2 as one token, 1-based frame
numbers, spaces in the header name); each recoverable oddity is reported as a
warning on stderr. A malformed file is a one-line error naming the line.

Also reads .bap body-animation files (3.1 = 186 BAPs, 3.2 = 296) and Xface
.fdp face definitions (FAPU and feature-point zones); the kind is taken from
the content, not the extension.

--json prints exactly one object on stdout (DESIGN §9):
  {"version": "2.1", "fps": 25, "frames": 108, "faps": [3, 4, ...], "duration_s": 4.32}
(.bap: "baps" instead of "faps"; .fdp: {"fdp_version", "fapu0", "fapu", "points"}).

examples:
  fapstream inspect face.fap                 human-readable summary
  fapstream inspect --json face.fap | jq .faps
  fapstream inspect --strict greta.fap       exit 1 on any warning (validate a writer)

--strict also checks what other readers cannot take although this one does
(docs/fapfile.md, "What Xface's reader does"): a fractional fps in the header
(Xface truncates 12.5 to 12 and 29.97 to 29, so the animation drifts; write an
integer rate, e.g. 'fapstream export --fps 13') and '#' comment lines after
the header (Xface skips a comment only at the very start of the file; Greta
reads no comments at all).

exit codes: 0 ok, 1 unreadable or malformed file (or a warning with --strict), 2 usage."""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("file", metavar="FILE", help=".fap file (or .bap, .fdp) to read")
    parser.add_argument("--json", action="store_true",
                        help="print one JSON object (DESIGN §9) instead of text")
    parser.add_argument("--strict", action="store_true",
                        help="treat format and range warnings as errors (exit 1), and check what "
                             "Xface/Greta cannot read (fractional fps, comments after the header)")


def _ranges(numbers: tuple[int, ...]) -> str:
    """(3, 4, 5, 9) -> "3-5 9"."""
    out: list[str] = []
    for n in numbers:
        if out and int(out[-1].split("-")[-1]) == n - 1:
            out[-1] = f"{out[-1].split('-')[0]}-{n}"
        else:
            out.append(str(n))
    return " ".join(out)


def _number(x: float) -> int | float:
    return int(x) if float(x).is_integer() else float(x)


def _is_xml(path: str) -> bool:
    with open(path, "rb") as fh:
        head = fh.read(256).lstrip(b"\xef\xbb\xbf \t\r\n")
    return head.startswith(b"<")


def interop_warnings(path: str) -> list[str]:
    """What our reader accepts but Xface's (and Greta's) does not: one message per finding.

    A fractional fps in the header (Xface reads it as a float and keeps a short:
    12.5 -> 12) and ``#`` comment lines after the header (Xface's stream reader
    skips a comment only before the header; Greta reads none). ../shared/reference
    /mpeg4.md §5.1 and §5.3 give the readers' code paths.
    """
    out: list[str] = []
    header_seen = False
    comments: list[int] = []
    with open(path, "rb") as fh:
        for no, raw in enumerate(fh, start=1):
            line = raw.decode("latin-1").strip()
            if not line:
                continue
            if line.startswith("#"):
                if header_seen:
                    comments.append(no)
                continue
            if not header_seen:
                header_seen = True
                tokens = line.split()
                try:
                    fps = float(tokens[-2]) if len(tokens) >= 4 else None
                except ValueError:
                    fps = None
                if fps is not None and not math.isfinite(fps):
                    out.append(f"{path}:{no}: fps {tokens[-2]} is not a finite number: no reader can "
                               f"play it; write a real rate ('fapstream export --fps 25')")
                elif fps is not None and not fps.is_integer():
                    out.append(f"{path}:{no}: fps {tokens[-2]} is not an integer: Xface truncates it to "
                               f"{int(fps)} and readers that scan an integer (Greta, visage) fail; "
                               f"write an integer rate ('fapstream export --fps {max(1, round(fps))}')")
    if comments:
        more = f" (and {len(comments) - 1} more)" if len(comments) > 1 else ""
        out.append(f"{path}:{comments[0]}: '#' comment after the header{more}: Xface's reader stops there "
                   f"(it skips a comment only at the start of the file) and Greta reads no comments")
    return out


def run(args: argparse.Namespace) -> int:
    from fapstream.adapters.fapfile import BapFile, read_animation, read_fdp
    from fapstream.errors import FileFormatError

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        if _is_xml(args.file):
            data = read_fdp(args.file)
        else:
            data = read_animation(args.file)
    messages = [str(w.message) for w in caught]
    if args.strict and not hasattr(data, "fapu0"):
        messages += interop_warnings(args.file)
    for m in messages:
        print(f"fapstream: warning: {m}", file=sys.stderr)
    if args.strict and messages:
        raise FileFormatError(f"{len(messages)} warning(s) with --strict", path=args.file)

    if hasattr(data, "fapu0"):
        return _show_fdp(args, data)
    is_bap = isinstance(data, BapFile)
    driven = data.driven()
    if args.json:
        obj = {"version": data.version, "fps": _number(data.fps), "frames": len(data.records),
               ("baps" if is_bap else "faps"): list(driven), "duration_s": data.duration_s}
        print(json.dumps(obj))
        return 0
    kind = "BAP" if is_bap else "FAP"
    masks = {r.mask.tobytes() for r in data.records}
    header_note = "" if data.header_frames == len(data.records) else \
        f" (the header says {data.header_frames})"
    numbers = [r.frame_no for r in data.records]
    lines = [
        f"{args.file}: MPEG-4 {kind} file, version {data.version}",
        f"  name      {data.name}",
        f"  fps       {_number(data.fps)}",
        f"  frames    {len(data.records)}{header_note}"
        + (f", numbered {numbers[0]}..{numbers[-1]}" if numbers else ""),
        f"  duration  {data.duration_s:.3f} s",
        f"  masks     {len(masks)} distinct",
        f"  driven    {len(driven)} of {getattr(data, 'n_baps', 68)} {kind}s"
        + (f": {_ranges(driven)}" if driven else ""),
    ]
    if not is_bap:
        from fapstream.fap import FAPS, GROUPS

        for n in driven:
            f = FAPS[n - 1]
            lines.append(f"    {n:>2} {f.name:<22} {f.unit:<5} {GROUPS[f.group]}")
    print("\n".join(lines))
    return 0


def _show_fdp(args: argparse.Namespace, fdp) -> int:
    if args.json:
        print(json.dumps({"fdp_version": fdp.version, "fapu0": fdp.fapu0, "fapu": fdp.fapu,
                          "points": len(fdp.points)}))
        return 0
    names = sorted({p.name for p in fdp.points}, key=lambda s: tuple(int(x) for x in s.split(".")
                                                                     if x.isdigit()))
    lines = [f"{args.file}: Xface face definition, file version {fdp.version}",
             "  FAPU      " + "  ".join(f"{k}={v:g}" for k, v in fdp.fapu0.items()),
             f"  points    {len(fdp.points)} entries, feature points {' '.join(names)}",
             f"  influences {sum(len(p.influences) for p in fdp.points)}"]
    print("\n".join(lines))
    return 0
