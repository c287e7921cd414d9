"""docs/protocol.md says what the code does: its byte examples and its client example.

The Python example (plain pyzmq + msgpack, no fapstream import) runs against
the real producer on free loopback ports; the hex dumps are compared with the
golden vectors and with ``fapstream.wire``.
"""
from __future__ import annotations

import re
import subprocess
import sys
import threading
from pathlib import Path

import pytest

from fapstream import wire

from . import schemacheck

DOC = (Path(__file__).resolve().parents[2] / "docs" / "protocol.md").read_text(encoding="utf-8")


def _blocks(lang: str = "") -> list[str]:
    return re.findall(rf"```{lang}\n(.*?)```", DOC, re.S)


def test_heartbeat_byte_dump_is_the_golden_vector():
    dump = next(b for b in _blocks() if b.startswith("85 "))
    hexes = "".join(re.match(r"^((?:[0-9a-f]{2} ?)+)", line.strip()).group(1)
                    for line in dump.splitlines() if line.strip())
    data = bytes.fromhex(hexes.replace(" ", ""))
    assert data == (schemacheck.SCHEMAS / "vectors" / "heartbeat.default.msgpack").read_bytes()


def test_mask_and_fap_examples():
    assert "mask  = 85 01 00 00 00 00 00 00 08" in DOC
    assert wire.pack_mask([1, 3, 8, 9, 68]).hex(" ") == "85 01 00 00 00 00 00 00 08"
    line = next(ln for ln in DOC.splitlines() if ln.startswith("00 00 00 00 | 00 00 00 00 | 2c"))
    assert bytes.fromhex(line.replace("|", "").replace("...", "")) == \
        wire.pack_fap({3: 300, 5: -2})[:24]


def test_documented_limits_are_the_code_limits():
    assert f"| 64 KiB ({wire.MAX_DATA_MESSAGE} bytes) |" in DOC
    assert f"| `audio.pcm` | {wire.MAX_AUDIO_PCM} bytes |" in DOC
    assert f"| 4 MiB ({wire.MAX_CONTROL_REQUEST} bytes) |" in DOC
    assert f"| {wire.MAX_SEGMENTS} |" in DOC and f"| {wire.MAX_TEXT} characters |" in DOC


def test_documented_timings_are_the_service_constants():
    from fapstream import producer, transport

    assert producer.HEARTBEAT_NS == 250_000_000 and "every 250 ms" in DOC
    assert transport.LOST_AFTER_NS == 750_000_000 and "lost after 750 ms" in DOC
    assert producer.HELLO_NS == 1_000_000_000 and "repeated every second" in DOC
    assert producer.CANCEL_RAMP_NS == 150_000_000 and "within 150 ms" in DOC
    assert producer.LEAD_NS == 100_000_000 and "(default 100 ms)" in DOC
    assert f"({transport.DEFAULT_HWM} messages per subscriber pipe" in DOC


def test_python_example_runs_against_the_producer(tmp_path, ports):
    from fapstream.producer import Producer

    port, ctl_port = ports
    code = _blocks("python")[-1]
    assert "import fapstream" not in code and "from fapstream" not in code
    code = code.replace("127.0.0.1:5570", f"127.0.0.1:{port}") \
               .replace("127.0.0.1:5571", f"127.0.0.1:{ctl_port}")
    script = tmp_path / "client.py"
    script.write_text(code, encoding="utf-8")
    producer = Producer(f"tcp://127.0.0.1:{port}", f"tcp://127.0.0.1:{ctl_port}")
    thread = threading.Thread(target=producer.run, daemon=True)
    thread.start()
    try:
        proc = subprocess.run([sys.executable, str(script)], capture_output=True, text=True,
                              timeout=60)
    finally:
        producer.stop()
        thread.join(10)
        producer.close()
    assert proc.returncode == 0, proc.stderr[-2000:]
    lines = proc.stdout.strip().splitlines()
    assert lines[-1] == "end: done", proc.stdout[-2000:]
    frames = [ln.split(" ", 3) for ln in lines[:-1]]
    assert len(frames) >= 5
    seqs = [int(f[0]) for f in frames]
    assert seqs == sorted(seqs)
    assert any(f[2] not in ("None", "0") for f in frames), "no frame drove FAP 3 (open_jaw)"


if __name__ == "__main__":  # pragma: no cover
    sys.exit(pytest.main([__file__]))
