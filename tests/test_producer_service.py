"""The real service end to end: `fapstream serve` in a subprocess, the real synthesize, a foreign
client (plain pyzmq + msgpack) checked against schemas/, SIGTERM, SIGKILL, and the CLI."""
from __future__ import annotations

import importlib.util
import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from tests.helpers import ManualClock, wait_until

REPO = Path(__file__).resolve().parents[1]
PY = sys.executable


def _schemacheck():
    spec = importlib.util.spec_from_file_location("schemacheck", REPO / "tests" / "wire" / "schemacheck.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def free_port() -> int:
    import socket
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Server:
    def __init__(self, *extra: str):
        self.pub = f"tcp://127.0.0.1:{free_port()}"
        self.ctl = f"tcp://127.0.0.1:{free_port()}"
        self.proc = subprocess.Popen([PY, "-m", "fapstream", "serve", "--pub", self.pub, "--ctl", self.ctl,
                                      *extra], stderr=subprocess.PIPE, text=True, cwd=REPO)
        from fapstream.client import Client
        from fapstream.errors import TransportError

        deadline = time.monotonic() + 30
        while True:  # wait until it answers (a hang guard, not a timing assertion)
            try:
                with Client(self.ctl, timeout_ms=500) as c:
                    c.ping()
                return
            except TransportError as e:
                if self.proc.poll() is not None or time.monotonic() > deadline:
                    raise RuntimeError(f"serve did not start: {self.proc.stderr.read()}") from e

    def stop(self) -> int:
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGTERM)
        try:
            return self.proc.wait(10)
        finally:
            if self.proc.poll() is None:
                self.proc.kill()
            self.proc.stderr.close()


@pytest.fixture(scope="module")
def server():
    s = Server("--fps", "50")
    yield s
    s.stop()


def cli(*args: str, timeout: float = 60) -> subprocess.CompletedProcess:
    return subprocess.run([PY, "-m", "fapstream", *args], capture_output=True, text=True, timeout=timeout,
                          cwd=REPO)


# --- the foreign client: plain pyzmq + msgpack, no fapstream imports -------------------------------

def foreign_session(pub: str, ctl: str) -> tuple[list, list]:
    """Subscribe, drive the control socket, collect (topic, decoded payload) and (op, reply)."""
    import msgpack
    import zmq

    ctx = zmq.Context()
    sub = ctx.socket(zmq.SUB)
    sub.linger = 0
    sub.setsockopt(zmq.SUBSCRIBE, b"default/")
    sub.setsockopt(zmq.MAXMSGSIZE, 65536)
    sub.rcvtimeo = 5000
    sub.connect(pub)
    req = ctx.socket(zmq.REQ)
    req.linger = 0
    req.rcvtimeo = 10000
    req.connect(ctl)
    data, replies = [], []

    def recv():
        topic, payload = sub.recv_multipart()
        msg = msgpack.unpackb(payload, raw=False)
        data.append((topic.decode(), msg))
        return msg

    def call(op, **fields):
        req.send(msgpack.packb({"op": op, "v": 1, **fields}))
        reply = msgpack.unpackb(req.recv(), raw=False)
        replies.append((op, reply))
        return reply

    try:
        while recv()["type"] != "hello":   # subscribed (hello comes every second)
            pass
        say = call("say", text="Mám malou mámu.", lang="cs")
        pcm = b"".join(int(3000 * ((i // 20) % 2) - 1500).to_bytes(2, "little", signed=True)
                       for i in range(16000))  # 1 s of a square wave at 16 kHz
        pho = call("phonemes", lang="cs", segments=[
            {"phone": "m", "start_ns": 0, "dur_ns": 300_000_000},
            {"phone": "a", "start_ns": 300_000_000, "dur_ns": 400_000_000},
            {"phone": "$", "start_ns": 700_000_000, "dur_ns": 300_000_000}],
            audio={"rate": 16000, "channels": 1, "format": "s16le", "pcm": pcm})
        call("status")
        call("ping")
        call("cancel", utt=10**6)
        call("say", text="x", lang="cs", rate=7.5)           # an error reply
        ended = set()
        while ended != {say["utt"], pho["utt"]}:
            msg = recv()
            if msg["type"] == "end":
                ended.add(msg["utt"])
        return data, replies
    finally:
        sub.close()
        req.close()
        ctx.term()


def test_foreign_client_every_field_of_every_message_matches_the_schemas(server):
    data, replies = foreign_session(server.pub, server.ctl)
    sc = _schemacheck()
    seen = set()
    for topic, msg in data:
        kind = msg["type"]
        seen.add(kind)
        assert topic == f"default/{sc.schema(kind)['x-channel']}"
        assert sc.errors(kind, msg) == [], (kind, msg)
        props = list(sc.schema(kind)["properties"])
        assert list(msg) == [p for p in props if p in msg], f"{kind}: keys not in wire order"
    assert seen == {"hello", "heartbeat", "utterance", "frame", "audio", "end"}
    schema_of = {"say": "reply-say", "phonemes": "reply-say", "status": "reply-status",
                 "ping": "reply-ping", "cancel": "reply-cancel"}
    for op, reply in replies:
        name = schema_of[op] if reply["ok"] else "reply-error"
        assert sc.errors(name, reply) == [], (op, reply)
        assert list(reply) == [p for p in sc.schema(name)["properties"] if p in reply]
    assert [r["ok"] for _, r in replies] == [True, True, True, True, True, False]
    # the audio came back whole and in order, frames have continuous seq
    frames = [m for _, m in data if m["type"] == "frame"]
    assert [f["seq"] for f in frames] == list(range(frames[0]["seq"], frames[0]["seq"] + len(frames)))
    audio = [m for _, m in data if m["type"] == "audio"]
    assert sum(len(a["pcm"]) for a in audio) == 32000 and all(len(a["pcm"]) <= 65024 for a in audio)
    # frames are sent lead_ns ahead of their pts and paced: pts step by exactly one period
    hello = next(m for _, m in data if m["type"] == "hello")
    utt_frames = [f for f in frames if f["utt"] == replies[0][1]["utt"]]
    steps = {b["pts_ns"] - a["pts_ns"] for a, b in zip(utt_frames, utt_frames[1:])}
    assert steps == {round(1e9 / hello["fps"])}


def test_example_foreign_client_runs(server):
    r = subprocess.run([PY, str(REPO / "examples" / "foreign_client.py"), "Ahoj", server.pub, server.ctl],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr
    assert "reply {'ok': True" in r.stdout and "jaw (FAP 3) =" in r.stdout and " end " in r.stdout


def _records(path) -> int:
    """Whole records in a .faplog being written (0 before its header is there)."""
    import warnings

    from fapstream.errors import FileFormatError
    from fapstream.log import read_log

    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")        # a record half-written right now
            return sum(1 for _ in read_log(path)[1])
    except (OSError, FileFormatError):
        return 0


def test_cli_say_listen_record_replay_export(server, tmp_path):
    from fapstream.log import read_log

    rec = subprocess.Popen([PY, "-m", "fapstream", "record", "-o", str(tmp_path / "a.faplog"), "--listen",
                            server.pub, "--until-end", "--duration", "30"], cwd=REPO,
                           stderr=subprocess.PIPE, text=True)
    listen = subprocess.Popen([PY, "-m", "fapstream", "listen", "--json", "--duration", "30", server.pub],
                              cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    # both joined: listen prints the first message it hears (a heartbeat within 250 ms, a hello
    # within 1 s; --duration bounds the wait), record writes it to its log
    lines = [json.loads(listen.stdout.readline() or "null")]
    assert lines[0] is not None, listen.stderr.read()
    wait_until(lambda: _records(tmp_path / "a.faplog") > 0, what="the recorder's first record")
    st = json.loads(cli("say", "--status", "--json", "--ctl", server.ctl).stdout)
    assert st["ok"] is True and st["state"] in ("idle", "speaking")
    r = cli("say", "--ctl", server.ctl, "Dobrý den")
    assert r.returncode == 0 and r.stdout.startswith("utt "), r.stderr
    utt = int(r.stdout.split()[1])
    assert rec.wait(30) == 0, rec.stderr.read()
    for line in listen.stdout:
        lines.append(json.loads(line))
        if lines[-1]["type"] == "end" and lines[-1]["utt"] == utt:
            break
    listen.terminate()
    listen.wait(10)
    listen.stdout.close()
    listen.stderr.close()
    frames = [o for o in lines if o["type"] == "frame" and o["utt"] == utt]
    assert frames and len(frames[0]["fap"]) == 68 and frames[0]["fap"][:2] == [None, None]
    assert set(frames[0]["tongue"]) == {"tongue_tip_height", "tongue_tip_advance", "tongue_body_height",
                                        "tongue_body_advance", "tongue_groove", "tongue_width"}
    assert "mask" not in frames[0]

    # replay the recording at max speed and record it again: the same bytes
    port = free_port()
    rec2 = subprocess.Popen([PY, "-m", "fapstream", "record", "-o", str(tmp_path / "b.faplog"), "--listen",
                             f"tcp://127.0.0.1:{port}", "--duration", "20", "--until-end"], cwd=REPO,
                            stderr=subprocess.PIPE, text=True)
    r = cli("replay", str(tmp_path / "a.faplog"), "--pub", f"tcp://127.0.0.1:{port}", "--speed", "max",
            "--wait", "20")
    assert r.returncode == 0, r.stderr
    replay_err = r.stderr
    assert rec2.wait(30) == 0
    rec.stderr.close()
    rec2.stderr.close()
    _, a = read_log(tmp_path / "a.faplog")
    _, b = read_log(tmp_path / "b.faplog")
    a = [(x.topic, x.payload) for x in a]
    b = [(x.topic, x.payload) for x in b]
    # the second recorder may have joined a few messages late; from there on, the same bytes
    assert b and b[0] in a, (len(a), len(b), replay_err)
    i = a.index(b[0])
    assert a[i:] == b, (len(a), len(b), i, replay_err)

    r = cli("export", str(tmp_path / "a.faplog"), "-o", str(tmp_path / "a.fap"))
    assert r.returncode == 0, r.stderr
    info = json.loads(cli("inspect", "--json", str(tmp_path / "a.fap")).stdout)
    assert info["fps"] == 50 and info["frames"] >= len(frames)
    r = cli("import", str(tmp_path / "a.fap"), "-o", str(tmp_path / "c.faplog"))
    assert r.returncode == 0, r.stderr


def test_sigterm_sends_end_for_the_running_utterance_and_exits_0():
    from fapstream.client import Client
    from fapstream.transport import Subscriber
    from fapstream.wire import End, Frame

    s = Server()
    try:
        with Subscriber(s.pub, stream="default") as sub:
            while not type(sub.recv(timeout_ms=5000)).__name__ == "Hello":
                pass
            with Client(s.ctl) as c:
                ok = c.say("Dobrý den, já jsem mluvící hlava a umím česky.")
            while not isinstance(sub.recv(timeout_ms=5000), Frame):
                pass
            s.proc.send_signal(signal.SIGTERM)
            while not isinstance(msg := sub.recv(timeout_ms=5000), End):
                assert msg is not None, "no end after SIGTERM"
            assert (msg.utt, msg.reason) == (ok.utt, "cancelled")
        assert s.proc.wait(10) == 0
        assert "stopped" in s.proc.stderr.read()
    finally:
        s.stop()


def test_a_killed_producer_relaxes_subscribers_after_750ms_plus_one_frame():
    from fapstream.client import Client
    from fapstream.consumer import Lost
    from fapstream.transport import LOST_AFTER_NS, Subscriber
    from fapstream.wire import Frame

    s = Server()
    clock = ManualClock()
    try:
        with Subscriber(s.pub, stream="default", clock=clock) as sub:
            with Client(s.ctl) as c:
                c.say("Dobrý den, já jsem mluvící hlava.")
            frames = 0
            while frames < 5:
                frames += isinstance(sub.recv(timeout_ms=5000), Frame)
            s.proc.kill()
            s.proc.wait(10)
            while sub.recv(timeout_ms=300) is not None:   # what was in flight (the clock stands still)
                pass
            clock.advance(LOST_AFTER_NS - 1)
            assert sub.recv(timeout_ms=50) is None
            clock.advance(1)
            lost = sub.recv(timeout_ms=50)
            assert isinstance(lost, Lost) and lost.silence_ns == LOST_AFTER_NS
            neutral = sub.recv(timeout_ms=50)          # the very next message: relax now
            assert isinstance(neutral, Frame) and not neutral.driven().any()
            assert len(neutral.tongue) == 6
    finally:
        s.stop()


def test_cli_control_and_human_listen(server):
    r = cli("say", "--ping", "--ctl", server.ctl)
    assert r.returncode == 0 and r.stdout.startswith("ok, wall clock"), r.stderr
    r = cli("say", "--cancel", "--json", "--ctl", server.ctl)
    assert json.loads(r.stdout) == {"ok": True, "utt": None}
    r = cli("say", "--ctl", server.ctl, "--rate", "9", "ahoj")
    assert r.returncode == 1 and "rate" in r.stderr and r.stderr.count("\n") == 1
    r = cli("listen", "--duration", "1.6", server.pub)
    assert r.returncode == 0, r.stderr
    assert "hello session" in r.stdout                       # one readable line per event
    assert "messages" in r.stderr and "dropped 0, malformed 0" in r.stderr


# --- newcomer QA (folded in from test_qa_cli.py) --------------------
# Newcomer QA of the streaming commands: the mistakes a first user makes get one line and the right
# exit code, and `listen` stopped by SIGTERM (kill, timeout(1)) still prints its stats line.

@pytest.fixture(scope="module")
def plain_server():
    s = Server()
    yield s
    s.stop()


@pytest.mark.parametrize("text", ["", "   "])
def test_say_empty_text_is_one_line_before_any_request(plain_server, text):
    r = cli("say", "--ctl", plain_server.ctl, text)
    assert r.returncode == 1
    assert r.stderr == f"fapstream: error: no words in {text!r}\n"
    status = cli("say", "--ctl", plain_server.ctl, "--status", "--json")
    assert '"state": "idle"' in status.stdout and '"queue": []' in status.stdout  # nothing was sent


def test_say_unknown_language_is_a_usage_error():
    r = cli("say", "--lang", "de", "Hallo")             # refused before connecting: no server needed
    assert r.returncode == 2
    assert "argument --lang: invalid choice: 'de'" in r.stderr and "Traceback" not in r.stderr


def test_listen_sigterm_prints_the_stats_line_and_exits_0(plain_server):
    proc = subprocess.Popen([PY, "-m", "fapstream", "listen", plain_server.pub], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, cwd=REPO)
    try:
        first = proc.stdout.readline()                  # the first hello: it is subscribed and looping
        assert first.startswith("hello session"), first
        proc.send_signal(signal.SIGTERM)
        out, err = proc.communicate(timeout=20)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    assert proc.returncode == 0, err
    assert "Traceback" not in err
    (line,) = err.splitlines()
    assert line.startswith(tuple("0123456789")) and "messages" in line and "dropped 0, malformed 0" in line


@pytest.mark.parametrize("model,message", [
    ("nope", "'nope' is neither"),
    ("README.md", "README.md:1: not JSON"),             # a real file that is not a model
])
def test_serve_refuses_a_bad_model_at_start(model, message):

    r = subprocess.run([PY, "-m", "fapstream", "serve", "--model", model,
                        "--pub", f"tcp://127.0.0.1:{free_port()}", "--ctl", f"tcp://127.0.0.1:{free_port()}"],
                       capture_output=True, text=True, timeout=60, cwd=REPO)  # before: served, every say failed
    assert r.returncode == 1
    (line,) = r.stderr.splitlines()
    assert line.startswith("fapstream: error: ") and message in line, line


def test_replay_stopped_by_sigterm_says_so_and_exits_0(tmp_path):
    from fapstream.transport import Subscriber


    talk = tmp_path / "talk.faplog"
    r = cli("record", "-o", str(talk), "Dobrý den, já jsem mluvící hlava a dnes budu dlouho povídat o počasí.")
    assert r.returncode == 0, r.stderr
    total = int(r.stderr.split()[2])                    # "fapstream record: N records -> ..."
    pub = f"tcp://127.0.0.1:{free_port()}"
    proc = subprocess.Popen([PY, "-m", "fapstream", "replay", str(talk), "--pub", pub, "--wait", "20"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=REPO)
    try:
        with Subscriber(pub) as sub:
            for _ in range(200):                          # a hang guard: until the first record arrives
                sub.recv(timeout_ms=100)
                if sub.received:                          # a wire message (not a local Lost/neutral frame)
                    break
            assert sub.received
        proc.send_signal(signal.SIGTERM)                  # the recording spans seconds: mid-replay
        out, err = proc.communicate(timeout=20)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    assert proc.returncode == 0, err
    (line,) = err.splitlines()
    assert line.startswith("fapstream replay: ") and line.endswith(" dropped (stopped early)"), line
    assert 0 < int(line.split()[2]) < total


def test_listen_without_a_producer_counts_nothing_received():

    r = cli("listen", f"tcp://127.0.0.1:{free_port()}", "--duration", "3")   # nobody publishes there
    assert r.returncode == 0, r.stderr
    waiting, line = r.stderr.splitlines()          # after 2 s it says it is waiting (issue 19)
    assert waiting.startswith("fapstream listen: waiting for a producer on tcp://127.0.0.1:"), waiting
    # it used to say "2 messages, 1 frames": its own lost event and neutral frame
    assert line.startswith("0 messages, 0 frames (0.0/s), dropped 0, malformed 0"), line
    assert ("lost: no message for" in r.stdout) == line.endswith(", LOST")


def test_replay_stop_waits_for_the_send_in_progress():
    """The count race behind a flaky 'fapstream replay: 0 records sent' (a fresh clone under
    load): a signal that lands while a record is being sent stops the replay after its count."""
    from fapstream.cli.cmd_replay import _Stop
    stop = _Stop()
    stop.sending = True
    stop()                                   # mid-send: deferred, no exception here
    with pytest.raises(KeyboardInterrupt):
        stop.after_send()                    # ... but right after the record is counted
    with pytest.raises(KeyboardInterrupt):
        _Stop()()                            # between records: at once
