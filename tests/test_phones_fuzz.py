"""Fuzz the two new readers of issue 19: IPA input (`phonemes --input ipa`, ``phones.from_ipa``)
and `inspect --strict`'s interop scan of .fap files (``cmd_inspect.interop_warnings``).

from_ipa returns known phone symbols of the language or raises a one-line ValueError that
starts with "IPA "; interop_warnings returns one-line messages naming the file and never raises.
"""
from __future__ import annotations

from pathlib import Path

import pytest
from hypothesis import given, settings, strategies as st

from fapstream.cli.cmd_inspect import interop_warnings
from fapstream.phones import LANGS, from_ipa, inventory, to_ipa

from tests.fuzz.harness import check, examples, file_input

SEED_FAP = (Path(__file__).resolve().parents[1] / "examples" / "data" / "hello.fap").read_bytes()
IPA_CHARS = sorted({c for lang in LANGS for p in inventory(lang) for c in "".join(to_ipa(lang, [p]))}
                   | set("ˈˌ.:g\u0361\u035c |‖ \t\n#$x?"))


@settings(max_examples=examples(300), deadline=None)
@given(lang=st.sampled_from(LANGS),
       text=st.lists(st.sampled_from(IPA_CHARS), max_size=40).map("".join) | st.text(max_size=40))
def test_from_ipa_gives_known_phones_or_one_line_error(lang, text):
    try:
        phones = from_ipa(lang, text)
    except ValueError as e:
        msg = str(e)
        assert type(e) is ValueError and msg.startswith("IPA ") and "\n" not in msg, msg
        return
    known = set(inventory(lang))
    assert all(p in known for p in phones), phones


@settings(max_examples=examples(200), deadline=None)
@given(data=file_input(SEED_FAP))
def test_interop_scan_returns_one_line_findings(tmp_path_factory, data):
    path = tmp_path_factory.mktemp("strict") / "f.fap"
    found = check(interop_warnings, path, data, allowed=())
    assert isinstance(found, list)
    for msg in found:
        assert "\n" not in msg and msg.startswith(f"{path}:"), msg


@pytest.mark.parametrize("fps", ["inf", "-inf", "nan", "1e999"])
def test_interop_scan_names_a_non_finite_rate(tmp_path, fps):
    """Found by the fuzzer above: int(fps) of an 'inf' or 'nan' header rate raised."""
    path = tmp_path / "f.fap"
    path.write_bytes(SEED_FAP.replace(SEED_FAP.split(b"\n", 1)[0], f"2.1 hello {fps} 53".encode(), 1))
    found = interop_warnings(str(path))
    assert len(found) == 1 and f"fps {fps} is not a finite number" in found[0], found
