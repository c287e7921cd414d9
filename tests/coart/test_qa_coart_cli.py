"""Newcomer QA of the coarticulation commands: plot/visemes say what they wrote and name the file
when matplotlib cannot write its format; train runs on a terminal (with progress bars)."""
from __future__ import annotations

import pytest

from fapstream.cli import main


def test_plot_says_what_it_wrote(tmp_path, capsys):
    png = tmp_path / "okno.png"
    assert main(["plot", "--model", "targets", "--param", "protrusion", "Okno", "-o", str(png)]) == 0
    assert png.read_bytes()[:4] == b"\x89PNG"
    assert capsys.readouterr().err == f"fapstream plot: targets protrusion of 'Okno' -> {png}\n"


def test_plot_to_an_unknown_format_names_the_file(tmp_path, capsys):
    out = tmp_path / "okno.txt"
    assert main(["plot", "Okno", "-o", str(out)]) == 1
    (line,) = capsys.readouterr().err.splitlines()
    assert line.startswith(f"fapstream: error: {out}: Format 'txt' is not supported"), line


def test_visemes_dendrogram_to_an_unknown_format_names_the_file(tmp_path, capsys):
    out = tmp_path / "tree.txt"
    assert main(["visemes", "--model", "targets", "-o", str(out)]) == 1
    (line,) = capsys.readouterr().err.splitlines()
    assert line.startswith(f"fapstream: error: {out}: Format 'txt' is not supported"), line
    png = tmp_path / "tree.png"
    assert main(["visemes", "--model", "targets", "-o", str(png), "--json"]) == 0
    captured = capsys.readouterr()
    assert png.read_bytes()[:4] == b"\x89PNG" and captured.out.startswith("{")  # stdout stays JSON
    assert captured.err == f"fapstream visemes: dendrogram -> {png}\n"


@pytest.mark.parametrize("kind", ["cm", "targets"])
def test_train_on_a_terminal_shows_progress_and_finishes(shared, tmp_path, kind):
    """On a terminal `train --model targets` crashed: `if pb` on a tqdm bar without a total raises."""
    import os
    import pty
    import subprocess
    import sys

    out = tmp_path / f"{kind}.json"
    master, slave = pty.openpty()                        # stderr is a terminal: the bars are on
    try:
        proc = subprocess.Popen([sys.executable, "-m", "fapstream", "train", "--model", kind, "--data",
                                 str(shared / "data" / "mocha_timit_fsew0_001"), "-o", str(out)],
                                stderr=slave, stdout=subprocess.DEVNULL)
        os.close(slave)
        err = b""
        while True:                                      # read as it writes: a full pty would block it
            try:
                chunk = os.read(master, 65536)
            except OSError:                              # EIO: the child exited, the terminal closed
                break
            if not chunk:
                break
            err += chunk
        proc.wait(timeout=300)
    finally:
        os.close(master)
    text = err.decode("utf-8", "replace")
    assert proc.returncode == 0, text
    assert "Traceback" not in text and f"{kind} model for en: " in text
    assert out.is_file()
