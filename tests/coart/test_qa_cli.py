"""Newcomer QA of `fapstream plot`: it says what it wrote, and an output format matplotlib cannot
write is one line naming the file."""
from __future__ import annotations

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
