"""``fapstream replay``: republish a ``.faplog`` file's exact bytes with the recorded spacing."""
from __future__ import annotations

import argparse
import sys

NAME = "replay"
HELP = "republish a .faplog recording (same bytes, recorded spacing or --speed)"
ORDER = 44
DESCRIPTION = """\
Bind a data socket and send every record of FILE.faplog unchanged (topic and
payload bytes as recorded), spaced as they were received (--speed 2 twice as
fast, --speed max as fast as possible). Pacing aims at absolute targets, so
one late wake-up never delays the records after it. Subscribers see the
original stream: same session, seq, pts. A truncated file replays up to its
last whole record, with a warning.

examples:
  fapstream replay talk.faplog                            on tcp://127.0.0.1:5570
  fapstream replay talk.faplog --pub tcp://127.0.0.1:6000 --speed max
  fapstream replay talk.faplog & fapstream listen --json

exit codes: 0 ok, 1 unreadable file or cannot bind, 2 usage."""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from ..sources import DEFAULT_PUB

    parser.add_argument("file", metavar="FILE.faplog", help="the recording")
    parser.add_argument("--pub", default=DEFAULT_PUB, metavar="ENDPOINT",
                        help=f"data socket to bind (default {DEFAULT_PUB})")
    parser.add_argument("--speed", default="1.0", help="1.0 = as recorded, 2 = twice as fast, max")
    parser.add_argument("--wait", type=float, default=1.0, metavar="S",
                        help="wait up to S seconds for a first subscriber before sending (default 1)")


def run(args: argparse.Namespace) -> int:
    from ..errors import ConfigError
    from ..log import read_log, replay
    from ..transport import Publisher

    if args.speed == "max":
        speed = None
    else:
        try:
            speed = float(args.speed)
        except ValueError:
            raise ConfigError(f"--speed {args.speed!r}: a number > 0 or 'max'") from None
        if not speed > 0:
            raise ConfigError(f"--speed {args.speed!r}: a number > 0 or 'max'")
    _, records = read_log(args.file)
    with Publisher(args.pub) as pub:
        if args.wait > 0:
            pub.wait_for_subscriber(int(args.wait * 1000))
        n = replay(records, pub.send_raw, speed=speed)
        print(f"fapstream replay: {n} records sent, {pub.dropped} dropped", file=sys.stderr)
    return 0
