"""Newcomer QA: `inspect`/`import` of the wrong kind of file say what it is, instead of quoting
its bytes as a "header version" ('\\x84¦format\\xadfapstream-log§...' is not a number)."""
from __future__ import annotations

from fapstream.cli import main


def test_a_faplog_given_as_fap_points_to_export(tmp_path, capsys):
    talk = tmp_path / "talk.faplog"
    assert main(["record", "-o", str(talk), "Dobrý den"]) == 0
    capsys.readouterr()
    for argv in (["inspect", str(talk)], ["import", str(talk), "-o", str(tmp_path / "x.faplog")]):
        assert main(argv) == 1
        assert capsys.readouterr().err == (f"fapstream: error: {talk}: a fapstream .faplog recording, "
                                           "not an MPEG-4 text file (convert it with 'fapstream export')\n")


def test_an_image_given_as_fap_is_binary_data(tmp_path, capsys):
    png = tmp_path / "face.png"
    assert main(["cartoon", "--default-face", str(png)]) == 0   # a real PNG
    capsys.readouterr()
    assert main(["inspect", str(png)]) == 1
    assert capsys.readouterr().err == f"fapstream: error: {png}: binary data, not a text MPEG-4 .fap/.bap file\n"


def test_real_files_still_read(conformance, capsys):
    for f in sorted((conformance / "fap").glob("*.fap")):
        assert main(["inspect", "--json", str(f)]) == 0, f
    capsys.readouterr()
