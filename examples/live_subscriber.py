"""Drive a consumer from a live stream with fapstream.Subscriber (relaxes the face when lost).

Run `fapstream serve`, then this (python examples/live_subscriber.py), then in another
terminal `fapstream say "Dobrý den"`: one bar per frame shows the jaw. It runs until Ctrl-C.
"""
from fapstream import Subscriber
from fapstream.consumer import Lost
from fapstream.wire import Frame, Heartbeat, Hello


class PrintJaw:
    """The smallest Consumer: shows the jaw opening (FAP 3) as a bar."""

    def open(self, hello: Hello) -> None:
        print(f"stream at {hello.fps:g} fps, tongue channels {hello.tongue_names}")

    def apply(self, frame: Frame) -> None:
        jaw = int(frame.fap_values()[2]) if frame.driven()[2] else 0   # undriven -> our rest value
        print(f"{frame.seq:6d} {'#' * max(0, jaw // 20)}")

    def on_event(self, event) -> None:
        if isinstance(event, Lost):
            print(f"producer lost after {event.silence_ns / 1e6:.0f} ms: relaxing")
        elif isinstance(event, (Heartbeat, Hello)):
            pass                              # 4 heartbeats and 1 hello a second: keep the screen quiet
        else:
            print(type(event).__name__)

    def close(self) -> None:
        pass


if __name__ == "__main__":
    from fapstream.consumer import feed

    with Subscriber("tcp://127.0.0.1:5570", stream="default") as sub:
        try:
            feed(PrintJaw(), sub)
        except KeyboardInterrupt:
            print(f"received {sub.received}, dropped {sub.dropped}, malformed {sub.malformed}")
