"""Newcomer QA of `fapstream cartoon`: a source without frames (an empty recording, a --listen
stopped before the producer spoke) is an error that says nothing was written, not a claim of
"0 frames -> OUT" with no OUT on disk."""
from __future__ import annotations

from fapstream import log
from fapstream.cli import main


def test_empty_recording_writes_nothing_and_says_so(tmp_path, capsys):
    empty = tmp_path / "empty.faplog"
    with log.LogWriter(empty, endpoint="tcp://127.0.0.1:5570"):
        pass                                            # what `record --listen` leaves with no producer
    out = tmp_path / "talk.gif"
    assert main(["cartoon", "--from", str(empty), "-o", str(out)]) == 1
    assert capsys.readouterr().err == f"fapstream: error: {out}: nothing written: the source sent no frames\n"
    assert not out.exists()


def test_a_real_recording_still_renders(tmp_path, capsys):
    talk = tmp_path / "talk.faplog"
    assert main(["record", "-o", str(talk), "Ahoj"]) == 0
    out = tmp_path / "talk.gif"
    assert main(["cartoon", "--from", str(talk), "-o", str(out)]) == 0
    assert out.read_bytes()[:6] == b"GIF89a"
    assert "frames at 25 fps, no audio -> " in capsys.readouterr().err
