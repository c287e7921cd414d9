"""``fapstream replay``: republish a ``.faplog`` file's exact bytes with the recorded spacing."""
from __future__ import annotations

import argparse
import signal
import sys

from ..protocol import DEFAULT_DATA_ENDPOINT

NAME = "replay"
HELP = "republish a .faplog recording (same bytes, recorded spacing or --speed)"
ORDER = 44
DESCRIPTION = f"""\
Bind a data socket and send every record of FILE.faplog unchanged (topic and
payload bytes as recorded), spaced as they were received (--speed 2 twice as
fast, --speed max as fast as possible). Pacing aims at absolute targets, so
one late wake-up never delays the records after it. Subscribers see the
original stream: same session, seq, pts. A truncated file replays up to its
last whole record, with a warning. A record over the 64 KiB data limit is
skipped (it would disconnect every subscriber) and a gap over 10 s between two
records (a corrupted recv_ns) is shortened to 10 s, each with a warning.

With --nats URL --jetstream NAME the records come from a JetStream stream that
'fapstream bridge nats --jetstream NAME' recorded (--stream picks one stream).

examples:
  fapstream replay talk.faplog                            on {DEFAULT_DATA_ENDPOINT}
  fapstream replay talk.faplog --pub tcp://127.0.0.1:6000 --speed max
  fapstream replay talk.faplog & fapstream listen --json
  fapstream replay --nats nats://127.0.0.1:4222 --jetstream talks --stream default

exit codes: 0 ok (also Ctrl-C or SIGTERM), 1 unreadable file or cannot bind, 2 usage."""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from .sources import DEFAULT_PUB

    parser.add_argument("file", metavar="FILE.faplog", nargs="?", help="the recording (or --nats)")
    parser.add_argument("--nats", metavar="URL", help="read the records from NATS JetStream instead")
    parser.add_argument("--jetstream", metavar="NAME", help="with --nats: the JetStream stream to read")
    parser.add_argument("--stream", help="with --nats: only this fapstream stream (default all)")
    parser.add_argument("--pub", default=DEFAULT_PUB, metavar="ENDPOINT",
                        help=f"data socket to bind (default {DEFAULT_PUB})")
    parser.add_argument("--speed", default="1.0", help="1.0 = as recorded, 2 = twice as fast, max")
    parser.add_argument("--wait", type=float, default=1.0, metavar="S",
                        help="wait up to S seconds for a first subscriber before sending (default 1)")


def run(args: argparse.Namespace) -> int:
    from ..errors import ConfigError
    from ..log import read_log

    if args.speed == "max":
        speed = None
    else:
        try:
            speed = float(args.speed)
        except ValueError:
            raise ConfigError(f"--speed {args.speed!r}: a number > 0 or 'max'") from None
        if not speed > 0:
            raise ConfigError(f"--speed {args.speed!r}: a number > 0 or 'max'")
    if args.nats:
        if args.file or not args.jetstream:
            raise ConfigError("--nats needs --jetstream NAME and no FILE")
        from ..nats_bridge import fetch_records

        records = iter(fetch_records(args.nats, args.jetstream, stream=args.stream))
    elif not args.file:
        raise ConfigError("give FILE.faplog, or --nats URL --jetstream NAME")
    else:
        _, records = read_log(args.file)
    from .helpers import on_signals

    stop = _Stop()
    with on_signals(stop, signals=(signal.SIGINT, signal.SIGTERM)):   # Ctrl-C, kill, timeout(1)
        return _replay(args, records, speed, stop)


class _Stop:
    """The signal handler of a replay: it stops the replay with ``KeyboardInterrupt``, but never
    between a record's send and its count (the count said 0 sent once while the first record
    had reached a subscriber), so "N records sent" is what left."""

    def __init__(self) -> None:
        self.sending = False
        self.pending = False

    def __call__(self) -> None:
        if self.sending:
            self.pending = True
        else:
            raise KeyboardInterrupt

    def after_send(self) -> None:
        self.sending = False
        if self.pending:
            raise KeyboardInterrupt


def _replay(args: argparse.Namespace, records, speed: float | None, stop: _Stop) -> int:
    from ..log import replay
    from ..transport import Publisher

    with Publisher(args.pub) as pub:
        if args.wait > 0:
            pub.wait_for_subscriber(int(args.wait * 1000))
        sent = [0]

        def send(topic: bytes, payload: bytes) -> None:
            stop.sending = True
            try:
                pub.send_raw(topic, payload)
                sent[0] += 1
            finally:
                stop.after_send()

        stopped = ""
        try:
            replay(records, send, speed=speed)
        except KeyboardInterrupt:  # Ctrl-C (or SIGTERM, see run) ends a replay early: not an error
            stopped = " (stopped early)"
        print(f"fapstream replay: {sent[0]} records sent, {pub.dropped} dropped{stopped}", file=sys.stderr)
    return 0
