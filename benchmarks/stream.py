"""Streaming benchmark: throughput, per-stage costs, latency at 60 fps, soak (DESIGN §6, issue 5).

Prints, in one run on loopback (publisher and subscribers in separate processes):

1. throughput of ``Publisher.send(frame)`` -> ``Subscriber.recv()`` with full
   encode and decode, as a ratio to raw pyzmq sending pre-encoded bytes of the
   same size (no codec), plus the per-stage costs (encode, send, receive,
   decode) and intermediate variants that show where the difference goes;
2. end-to-end latency from ``pts_ns - lead_ns`` (when the producer meant to
   send) to receipt, at 60 fps with 1 and 10 subscribers, from the real
   ``Producer`` and the real ``synthesize``, against raw pyzmq paced the same way;
3. with ``--minutes N``: a soak at 60 fps x 10 subscribers reporting sequence
   gaps (target 0) and memory growth (target flat);
4. with ``--freeze``: frame pacing of a real ``fapstream serve`` under the four
   hostile loads of issue 14 against a no-load baseline (``benchmarks/service.py``,
   which also measures CPU per stream and a 10 x 10 proxy fan-out).

Every number is the median of ``--repeats`` runs. The throughput variants are
interleaved per round and each ratio is taken against the raw run of the same
round (the load of a shared machine drifts); the per-stage costs are timed
interleaved too. CLOCK_MONOTONIC is shared by processes on one host, so one-way
latency is measured directly.

    python benchmarks/stream.py                 # throughput + latency (~1 min on 2 cores)
    python benchmarks/stream.py --quick         # fewer messages, shorter latency runs
    python benchmarks/stream.py --minutes 10    # + the soak
"""
from __future__ import annotations

import argparse
import multiprocessing as mp
import os
import statistics
import sys
import time

import zmq

sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))
sys.path.insert(0, os.path.dirname(__file__))

from _summary import add_quick, row  # noqa: E402

from fapstream.transport import Publisher, Subscriber  # noqa: E402
from fapstream.wire import FRAME_DECODER, FRAME_RECEIVE_DECODER, Encoder, Frame  # noqa: E402

CTX = mp.get_context("fork")
TOPIC = b"default/frame"


def sample_frame(seq: int = 0) -> Frame:
    """A real frame of the real synthesizer (so the payload size and fields are realistic)."""
    from fapstream.synth import synthesize

    import msgspec
    anim = synthesize("Dobrý den, já jsem mluvící hlava.", fps=60)
    f = max(anim.frames, key=lambda f: sum(f.driven()))
    return msgspec.structs.replace(f, seq=seq, pts_ns=10**12, wall_ns=time.time_ns(), utt=1)


def rss_kib(pid: int | str = "self") -> int:
    with open(f"/proc/{pid}/statm") as fh:
        return int(fh.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") // 1024


def med(xs):
    return statistics.median(xs)


def pct(xs, q):
    if not xs:
        return float("nan")
    xs = sorted(xs)
    return xs[min(len(xs) - 1, int(q / 100 * len(xs)))]


# -- 1. throughput ---------------------------------------------------------------------------

def _raw_sub(endpoint, n, ready, out):
    ctx = zmq.Context()
    s = ctx.socket(zmq.SUB)
    s.rcvhwm = 0
    s.setsockopt(zmq.SUBSCRIBE, b"default/")
    s.connect(endpoint)
    ready.set()
    s.recv_multipart()
    t0 = time.perf_counter()
    for _ in range(n - 1):
        s.recv_multipart()
    out.put(time.perf_counter() - t0)
    s.close(0)
    ctx.term()


def _our_sub(endpoint, n, ready, out, mode):
    sub = Subscriber(endpoint, stream="default", channels=("frame",))
    sub._sock.rcvhwm = 0  # as the raw baseline: measure the codec, not the queue
    ready.set()
    recv = sub.recv_raw if mode == "raw" else sub.recv
    recv()
    t0 = time.perf_counter()
    for _ in range(n - 1):
        recv()
    dt = time.perf_counter() - t0
    out.put((dt, sub.dropped, sub.malformed))
    sub.close()


def throughput(n: int, repeats: int) -> None:
    frame = sample_frame()
    payload = Encoder().encode(frame)
    print(f"\n== 1. throughput: {n} frames of {len(payload)} bytes (+{len(TOPIC)}-byte topic), tcp loopback")

    def run(kind: str) -> float:
        port = _free_port()
        ep = f"tcp://127.0.0.1:{port}"
        ready, out = CTX.Event(), CTX.Queue()
        if kind == "raw":
            p = CTX.Process(target=_raw_sub, args=(ep, n, ready, out))
        else:
            p = CTX.Process(target=_our_sub, args=(ep, n, ready, out, "raw" if kind == "ours-nodecode" else "full"))
        if kind == "raw":
            ctx = zmq.Context()
            s = ctx.socket(zmq.XPUB)
            s.sndhwm = 0
            s.bind(ep)
            p.start()
            ready.wait()
            s.recv()  # the subscription
            for _ in range(n):
                s.send(TOPIC, zmq.SNDMORE)
                s.send(payload)
            res = out.get()
            s.close(0)
            ctx.term()
            p.join()
            return n / res
        pub = Publisher(ep, hwm=10**7)
        p.start()
        ready.wait()
        pub.wait_for_subscriber(10_000)
        if kind == "ours-preencoded":
            for _ in range(n):
                pub.send_raw(TOPIC, payload)
        else:
            for _ in range(n):
                pub.send(frame)
        dt, dropped, malformed = out.get()
        assert dropped == 0 and malformed == 0 and pub.dropped == 0, (dropped, malformed, pub.dropped)
        pub.close()
        p.join()
        return n / dt

    # The variants are interleaved (raw, then each of ours, per round) and every ratio is
    # taken against the raw run of its own round: on a shared machine the load drifts
    # over a minute, and back-to-back blocks of one variant would measure the drift.
    kinds = ("raw", "ours-preencoded", "ours-nodecode", "ours")
    rates = {kind: [] for kind in kinds}
    ratios = {kind: [] for kind in kinds}
    for _ in range(repeats):
        for kind in kinds:
            rates[kind].append(run(kind))
        for kind in kinds:
            ratios[kind].append(rates[kind][-1] / rates["raw"][-1])
    rows = {kind: med(v) for kind, v in rates.items()}
    ratio = {kind: med(v) for kind, v in ratios.items()}
    labels = {"raw": "raw pyzmq, pre-encoded bytes, no decode (baseline)",
              "ours-preencoded": "Publisher.send_raw(pre-encoded) -> Subscriber.recv() (decode only)",
              "ours-nodecode": "Publisher.send(frame) (encode) -> Subscriber.recv_raw() (no decode)",
              "ours": "Publisher.send(frame) -> Subscriber.recv() (full encode + decode)"}
    for kind in kinds:
        spread = f"{min(ratios[kind]):.2f}-{max(ratios[kind]):.2f}"
        print(f"  {labels[kind]:<72} {rows[kind] / 1e3:8.0f} k msg/s   ratio {ratio[kind]:.2f} "
              f"(rounds {spread})")

    # per-stage costs, in one process: every stage is timed once per round, the stages
    # interleaved, 20 rounds of 10 000 calls; the median per stage (load drifts, so a
    # stage timed in one block would carry the drift into the differences below)
    import msgspec
    from fapstream.transport import SubscriberCore

    enc = Encoder()
    untyped = msgspec.msgpack.Decoder()
    decoded = FRAME_DECODER.decode(payload)
    k = 10_000
    # the subscriber's bookkeeping around the decode (route, seq gap, silence clock), on
    # frames with increasing seq as on the wire, against decoding the same payloads
    core = SubscriberCore("default", strict=False, lost_after_ns=10**18, clock=time.monotonic_ns)
    seq_payloads = [enc.encode(msgspec.structs.replace(frame, seq=i)) for i in range(k)]
    on_message = core.on_message
    decode = FRAME_DECODER.decode
    post_init = Frame.__post_init__
    def loop(fn, arg):
        def run() -> None:
            for _ in range(k):
                fn(arg)
        return run

    def over_payloads(fn):
        def run() -> None:
            for pl in seq_payloads:
                fn(pl)
        return run

    stages = {
        "encode": loop(enc.encode, frame),
        "decode": loop(decode, payload),
        "untyped": loop(untyped.decode, payload),
        "post_init": loop(post_init, decoded),
        "on_message": over_payloads(lambda pl: on_message(TOPIC, pl)),
        "decode_seq": over_payloads(lambda pl: FRAME_RECEIVE_DECODER.decode(pl)),
        "receive_decode": loop(FRAME_RECEIVE_DECODER.decode, payload),
    }
    times = {name: [] for name in stages}
    for _ in range(20):
        for name, fn in stages.items():
            t0 = time.perf_counter()
            fn()
            times[name].append((time.perf_counter() - t0) / k * 1e6)
    us = {name: med(v) for name, v in times.items()}
    assert core.malformed == 0
    e_us, d_us, du_us, post_us = us["encode"], us["decode"], us["untyped"], us["post_init"]
    om_us, dq_us = us["on_message"], us["decode_seq"]
    print(f"  per message: encode {e_us:.2f} us; canonical typed decode {d_us:.2f} us = untyped msgpack "
          f"parse {du_us:.2f} us + typed build/constraints + Frame.__post_init__ checks {post_us:.2f} us; "
          f"receive-path decode {us['receive_decode']:.2f} us; subscriber bookkeeping {om_us - dq_us:.2f} us "
          f"(on_message {om_us:.2f} - receive-path decode {dq_us:.2f})")
    raw_us = 1e6 / rows["raw"]
    print(f"  per message on the wire (raw): {raw_us:.2f} us; ours {1e6 / rows['ours']:.2f} us; "
          f"send-side encode adds {1e6 / rows['ours-nodecode'] - raw_us:+.2f} us, "
          f"receive-side decode+bookkeeping adds {1e6 / rows['ours-preencoded'] - raw_us:+.2f} us")
    verdict = "meets" if ratio["ours"] >= 0.8 else "MISSES"
    print(f"  full codec / raw = {ratio['ours']:.2f}, median of {repeats} same-round ratios "
          f"({verdict} the >= 0.8 target)")
    row("encode + decode throughput (tcp, 2 processes)", f"{rows['raw'] / 1e3:.0f} k msg/s raw pyzmq",
        f"{rows['ours'] / 1e3:.0f} k msg/s", ratio["ours"], ">= 0.8", ratio["ours"] >= 0.8)
    row("  receive side only (send_raw -> recv)", f"{rows['raw'] / 1e3:.0f} k msg/s raw pyzmq",
        f"{rows['ours-preencoded'] / 1e3:.0f} k msg/s", ratio["ours-preencoded"], "-", None)


def receive_cpu(n: int) -> None:
    """CPU time (this thread's, so other processes' load does not count) per received
    message, on one socket filled beforehand: raw ``recv_multipart`` vs the subscriber
    with the fast receive path vs the same loop with the canonical decoder, the
    variants taking turns in chunks of 500 messages (medians over the chunks)."""
    import msgspec
    from fapstream import wire

    frame = sample_frame()
    enc = Encoder()
    payloads = [enc.encode(msgspec.structs.replace(frame, seq=i)) for i in range(n)]
    ctx = zmq.Context()
    pub = ctx.socket(zmq.XPUB)
    pub.sndhwm = 0
    port = pub.bind_to_random_port("tcp://127.0.0.1")
    sub = Subscriber(f"tcp://127.0.0.1:{port}", stream="default", channels=("frame",))
    sub._sock.rcvhwm = 0
    pub.recv()
    time.sleep(0.2)
    for pl in payloads:
        pub.send(TOPIC, zmq.SNDMORE)
        pub.send(pl)
    sock, core = sub._sock, sub._core
    deadline = time.monotonic() + 30
    while sock.getsockopt(zmq.EVENTS) & zmq.POLLIN == 0 and time.monotonic() < deadline:
        time.sleep(0.05)
    time.sleep(1.0)  # the rest arrives
    chunk = 500
    recv = sub.recv

    def raw():
        for _ in range(chunk):
            sock.recv_multipart()

    frame_topic = core._frame_topic

    def fast():   # the drain loop's frame path (SubscriberCore.on_frame)
        core._frame_topic = frame_topic
        for _ in range(chunk):
            recv()

    def canonical():   # the general path (on_message) with the canonical decoder
        core._frame_topic = b""
        core._routes[TOPIC] = ("frame", wire.FRAME_DECODER)
        for _ in range(chunk):
            recv()

    variants = {"raw": raw, "fast": fast, "canonical": canonical}
    us = {k: [] for k in variants}
    done = 0
    while done + chunk * len(variants) <= n:
        for k, fn in variants.items():
            t0 = time.thread_time()
            fn()
            us[k].append((time.thread_time() - t0) / chunk * 1e6)
            done += chunk
    # (the raw chunks take messages past the subscriber's bookkeeping: it counts them as gaps)
    assert sub.malformed == 0, sub.malformed
    sub.close()
    pub.close(0)
    ctx.term()
    m = {k: med(v) for k, v in us.items()}
    print(f"\n== 1b. receive CPU per message ({len(us['raw'])} chunks of {chunk} each, thread time)")
    print(f"  raw recv_multipart {m['raw']:.2f} us; Subscriber.recv, fast receive path {m['fast']:.2f} us; "
          f"same loop, canonical Frame decoder {m['canonical']:.2f} us")
    row("receive CPU per frame (thread time)", f"{m['raw']:.2f} us raw recv_multipart",
        f"{m['fast']:.2f} us", m["raw"] / m["fast"], ">= 0.8", m["raw"] / m["fast"] >= 0.8)
    row("  fast receive path vs canonical decoder", f"{m['canonical']:.2f} us canonical",
        f"{m['fast']:.2f} us", m["canonical"] / m["fast"], "-", None)


def _free_port() -> int:
    import socket
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


# -- 2. latency --------------------------------------------------------------------------------

def _lat_sub(endpoint, stop_after, ready, out, raw, lead_ns):
    lat = []
    gaps = 0
    if raw is True:
        ctx = zmq.Context()
        s = ctx.socket(zmq.SUB)
        s.setsockopt(zmq.SUBSCRIBE, b"default/")
        s.connect(endpoint)
        ready.set()
        between = []   # the same messages, from the clock read between the two sends
        while len(lat) < stop_after:
            if not s.poll(10_000):
                break
            _, payload = s.recv_multipart()
            now = time.monotonic_ns()
            lat.append(now - int.from_bytes(payload[:8], "little"))
            between.append(now - int.from_bytes(payload[8:16], "little"))
        gaps = between   # (raw runs have no seq gaps: this slot carries the second clock)
        s.close(0)
        ctx.term()
    elif raw == "producer":  # raw pyzmq on the Producer's stream: frames' pts_ns, no fapstream
        import msgspec
        untyped = msgspec.msgpack.Decoder()
        ctx = zmq.Context()
        s = ctx.socket(zmq.SUB)
        s.setsockopt(zmq.SUBSCRIBE, b"default/frame")
        s.connect(endpoint)
        ready.set()
        while len(lat) < stop_after:
            if not s.poll(10_000):
                break
            _, payload = s.recv_multipart()
            now = time.monotonic_ns()
            lat.append(now - (untyped.decode(payload)["pts_ns"] - lead_ns))
        s.close(0)
        ctx.term()
    else:
        sub = Subscriber(endpoint, stream="default")
        ready.set()
        while len(lat) < stop_after:
            msg = sub.recv(timeout_ms=10_000)
            if msg is None:
                break
            if isinstance(msg, Frame):
                lat.append(time.monotonic_ns() - (msg.pts_ns - lead_ns))
        gaps = sub.dropped
        sub.close()
    out.put((lat, gaps, rss_kib()))


def _producer_proc(endpoint, seconds, fps, ready_subs, n_subs, texts_per_s=None):
    from fapstream.producer import Producer
    from fapstream.synth import synthesize

    p = Producer(endpoint, None, fps=fps, synthesize=synthesize)
    for _ in range(400):  # the subscribers connect (XPUB reports one subscription per topic only)
        if ready_subs.value >= n_subs:
            break
        time.sleep(0.05)
    p.publisher.wait_for_subscriber(5000)
    time.sleep(0.3)  # every subscription registered
    text = "Dobrý den, já jsem mluvící hlava a umím česky. Ahoj, jak se máš?"
    end = time.monotonic_ns() + int(seconds * 1e9)
    while time.monotonic_ns() < end:
        if not p.status().queue:
            p.say(text)
        p.run(until_ns=min(end, time.monotonic_ns() + 500_000_000))
    p.close()


def latency(frames: int, repeats: int) -> None:
    fps, lead_ns = 60.0, 100_000_000
    print(f"\n== 2. end-to-end latency, {fps:g} fps, {frames} frames per subscriber, "
          f"receipt - (pts_ns - lead_ns)")
    # the target row: raw paced and Producer -> Subscriber take turns, and each round's
    # ratio is taken against its own raw run (the VM's latency drifts by a third over
    # minutes: a baseline measured once, first, would carry that drift into the ratio)
    raw_p50, between_p50, ours_p50, ratios, ratios_between = [], [], [], [], []
    for _ in range(repeats):
        lat_raw, lat_between = _raw_latency_run(frames, fps)
        raw_p50.append(med(lat_raw))
        between_p50.append(med(lat_between))
        ours_p50.append(pct(_our_latency_run(frames, fps, lead_ns, 1)[0], 50))
        ratios.append(ours_p50[-1] / raw_p50[-1])
        ratios_between.append(ours_p50[-1] / between_p50[-1])
    raw, ratio = med(raw_p50), med(ratios)
    print(f"  raw pyzmq paced at 60/s (baseline, clock read before its sends): p50 {raw / 1e3:.0f} us; "
          f"Producer -> Subscriber: p50 {med(ours_p50) / 1e3:.0f} us; ratio {ratio:.2f} (median of "
          f"{repeats} same-round ratios, rounds {min(ratios):.2f}-{max(ratios):.2f})")
    print(f"  the same raw messages from the clock read between the two sends (the baseline before "
          f"2026-12-25): p50 {med(between_p50) / 1e3:.0f} us; ratio {med(ratios_between):.2f}")
    row("latency p50 at 60 fps, 1 subscriber", f"{raw / 1e3:.0f} us raw pyzmq paced",
        f"{med(ours_p50) / 1e3:.0f} us", ratio, "<= 1.2", ratio <= 1.2)
    row("  same, raw clock read between its two sends", f"{med(between_p50) / 1e3:.0f} us raw, old clock",
        f"{med(ours_p50) / 1e3:.0f} us", med(ratios_between), "-", None)
    # where the difference lies: the same Producer read by a raw pyzmq SUB (no fapstream
    # receive path) against our Subscriber, the two runs taking turns
    prod_raw, prod_ours = [], []
    for _ in range(max(1, repeats // 2)):
        prod_raw.append(pct(_our_latency_run(frames, fps, lead_ns, 1, raw="producer")[0], 50))
        prod_ours.append(pct(_our_latency_run(frames, fps, lead_ns, 1)[0], 50))
    print(f"  Producer -> raw pyzmq SUB: p50 {med(prod_raw) / 1e3:.0f} us; Producer -> Subscriber: p50 "
          f"{med(prod_ours) / 1e3:.0f} us (the receive path's share: "
          f"{(med(prod_ours) - med(prod_raw)) / 1e3:+.0f} us; the rest is the producer's send side)")
    row("  latency p50, Producer -> Subscriber / -> raw SUB", f"{med(prod_raw) / 1e3:.0f} us raw SUB",
        f"{med(prod_ours) / 1e3:.0f} us", med(prod_ours) / med(prod_raw), "-", None)
    p50s, p90s, p99s, gaps = [], [], [], 0
    for _ in range(max(1, repeats // 2)):
        lat, g = _our_latency_run(frames, fps, lead_ns, 10)
        p50s.append(pct(lat, 50))
        p90s.append(pct(lat, 90))
        p99s.append(pct(lat, 99))
        gaps += g
    print(f"  Producer -> 10 Subscribers: p50 {med(p50s) / 1e3:6.0f} us  p90 {med(p90s) / 1e3:6.0f} us  "
          f"p99 {med(p99s) / 1e3:7.0f} us  (p50 / raw {med(p50s) / raw:.1f}x; seq gaps {gaps})")
    print("  (p99 on this VM is dominated by scheduler stalls; reported, not chased)")


def _raw_latency_run(frames, fps):
    port = _free_port()
    ep = f"tcp://127.0.0.1:{port}"
    ready, out = CTX.Event(), CTX.Queue()
    p = CTX.Process(target=_lat_sub, args=(ep, frames, ready, out, True, 0))
    ctx = zmq.Context()
    s = ctx.socket(zmq.XPUB)
    s.bind(ep)
    p.start()
    ready.wait()
    s.recv()
    time.sleep(0.2)
    pad = bytes(len(Encoder().encode(sample_frame())) - 8)
    period = 1e9 / fps
    t0 = time.monotonic_ns()
    for k in range(frames + 5):
        target = t0 + int(k * period)
        while (left := target - time.monotonic_ns()) > 0:
            time.sleep(left / 1e9)
        # the clock starts where it does for the Producer (its due time): before the message's
        # first send, and after the wake-up (time.sleep oversleeps). Until 2026-12-25 it was
        # read between the two sends, which left the first send (~60 us cold, after a sleep)
        # out of the baseline; that clock is still carried and reported beside it.
        stamp = time.monotonic_ns().to_bytes(8, "little")
        s.send(TOPIC, zmq.SNDMORE)
        s.send(stamp + time.monotonic_ns().to_bytes(8, "little") + pad[8:])
    lat, between, _ = out.get()
    p.join()
    s.close(0)
    ctx.term()
    return lat[10:], between[10:]


def _our_latency_run(frames, fps, lead_ns, n_subs, raw=False):
    port = _free_port()
    ep = f"tcp://127.0.0.1:{port}"
    out = CTX.Queue()
    readies = [CTX.Event() for _ in range(n_subs)]
    subs = [CTX.Process(target=_lat_sub, args=(ep, frames, r, out, raw, lead_ns)) for r in readies]
    count = CTX.Value("i", 0)
    prod = CTX.Process(target=_producer_proc, args=(ep, frames / fps + 3, fps, count, n_subs))
    prod.start()
    for p, r in zip(subs, readies):
        p.start()
        r.wait()
        with count.get_lock():
            count.value += 1
    lat, gaps = [], 0
    for _ in subs:
        l, g, _ = out.get()
        lat += l[10:]
        gaps += g
    for p in subs:
        p.join()
    prod.terminate()
    prod.join()
    return lat, gaps


# -- 3. soak -------------------------------------------------------------------------------------

def _soak_sub(endpoint, seconds, ready, out):
    sub = Subscriber(endpoint, stream="default")
    ready.set()
    frames = 0
    rss0 = None
    t_end = time.monotonic() + seconds
    t_warm = time.monotonic() + min(30, seconds / 4)
    while time.monotonic() < t_end:
        msg = sub.recv(timeout_ms=1000)
        if isinstance(msg, Frame):
            frames += 1
        if rss0 is None and time.monotonic() > t_warm:
            rss0 = rss_kib()
    out.put((frames, sub.dropped, sub.malformed, rss0 or rss_kib(), rss_kib()))
    sub.close()


def soak(minutes: float) -> None:
    seconds = minutes * 60
    n_subs, fps = 10, 60.0
    print(f"\n== 3. soak: {minutes:g} min, {fps:g} fps x {n_subs} subscribers")
    ep = f"tcp://127.0.0.1:{_free_port()}"
    out = CTX.Queue()
    readies = [CTX.Event() for _ in range(n_subs)]
    count = CTX.Value("i", 0)
    prod = CTX.Process(target=_producer_proc, args=(ep, seconds + 5, fps, count, n_subs))
    prod.start()
    subs = [CTX.Process(target=_soak_sub, args=(ep, seconds, r, out)) for r in readies]
    for p, r in zip(subs, readies):
        p.start()
        r.wait()
        with count.get_lock():
            count.value += 1
    time.sleep(min(30, seconds / 4) + 1)
    prod_rss0 = rss_kib(prod.pid)
    res = [out.get() for _ in subs]
    prod_rss1 = rss_kib(prod.pid)
    for p in subs:
        p.join()
    prod.terminate()
    prod.join()
    frames = sum(r[0] for r in res)
    gaps = sum(r[1] for r in res)
    malformed = sum(r[2] for r in res)
    growth = [r[4] - r[3] for r in res]
    print(f"  frames received {frames} ({frames / n_subs / seconds:.1f}/s per subscriber), "
          f"seq gaps {gaps} (target 0), malformed {malformed}")
    print(f"  memory growth after warm-up: producer {prod_rss1 - prod_rss0:+d} KiB "
          f"(RSS {prod_rss1} KiB); subscribers median {med(growth):+.0f} KiB, max {max(growth):+d} KiB "
          f"(target flat)")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    add_quick(ap)
    ap.add_argument("--repeats", type=int, default=None, help="runs per number (median); default 5, quick 3")
    ap.add_argument("--minutes", type=float, default=0, help="also run the soak for this long")
    ap.add_argument("--skip", choices=["throughput", "receive", "latency"], action="append", default=[])
    ap.add_argument("--freeze", action="store_true", help="also frame pacing under hostile loads (issue 14)")
    args = ap.parse_args(argv)
    repeats = args.repeats or (3 if args.quick else 5)
    print(f"fapstream stream benchmark: {os.cpu_count()} CPUs, pyzmq {zmq.pyzmq_version()}, "
          f"libzmq {zmq.zmq_version()}, medians of {repeats} runs")
    if "throughput" not in args.skip:
        throughput(20_000 if args.quick else 200_000, repeats)
    if "receive" not in args.skip:
        receive_cpu(12_000 if args.quick else 60_000)
    if "latency" not in args.skip:
        latency(150 if args.quick else 300, 1 if args.quick else repeats)
    if args.minutes > 0:
        soak(args.minutes)
    if args.freeze:
        import service  # benchmarks/service.py, beside this script

        service.freeze(100_000 if args.quick else 1_000_000, 1 if args.quick else 3)
    return 0


if __name__ == "__main__":
    sys.exit(main())
