"""SiGML reader: real UEA file, hand-written samples per tier, bad input, and a fuzz run."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from fapstream.artic import ARTIC_PARAMS
from fapstream.errors import FileFormatError
from fapstream.signing import load_sigml, read_sigml, realize

DATA = Path(__file__).resolve().parents[1] / "data" / "signing"
LIP_OPEN = ARTIC_PARAMS.index("lip_open")


def test_uea_i_take_mug_reads_and_mouths():
    signs = load_sigml(DATA / "iTakeMug.sigml")
    assert [s.gloss for s in signs] == ["i", "take", "mug"]
    assert [s.tiers[0].items[0].value for s in signs] == ["a_I", "te_Ik", "mVg"]
    r = realize(signs, sign_duration_s=0.8, lang="en", fps=50)
    assert r.warnings == []
    phones = [s.phone for s in r.animation.utterance.segments if s.phone not in "#$"]
    assert phones == ["AE", "IH", "T", "EH", "IH", "K", "M", "AH", "G"]
    frames = r.animation.frames
    mug = r.windows[2]
    m = next(s for s in r.animation.utterance.segments if s.phone == "M")
    assert mug.start_ns <= m.start_ns < mug.start_ns + 0.3 * (mug.end_ns - mug.start_ns)
    closed = [f for f in frames if m.start_ns <= f.t_ns < m.end_ns and f.artic[LIP_OPEN] <= 0]
    assert closed, "the m of 'mug' does not close the lips"


def test_hand_written_gestural_sample_plays_every_tier():
    signs = load_sigml(DATA / "tiers_gestural.sigml")
    assert [s.gloss for s in signs] == ["QUESTION", "NOT", "YES", "BIG", "CARELESS"]
    q = signs[0].tiers[0]
    assert q.name == "facialexpr_tier" and len(q.steps) == 1 and len(q.steps[0]) == 2  # one parallel step
    assert q.steps[0][0].amount == 0.8 and signs[0].tiers[1].steps[0][0].speed == 0.8
    r = realize(signs, sign_duration_s=1.0, fps=25)
    assert r.warnings == []
    faps = np.array([f.fap_values() for f in r.animation.frames])
    for fap in (31, 48, 49, 39, 61, 45, 19):   # brows, pitch, yaw, cheek puff, nostril, tongue, lids
        assert np.abs(faps[:, fap - 1]).max() > 50, f"FAP {fap} never moves"


def test_hamnosys_sigml_is_read_like_gestural():
    signs = load_sigml(DATA / "tiers_hamnosys.sigml")
    why, tired = signs
    tiers = {t.name: [a.element + ":" + a.value for a in t.items] for t in why.tiers}
    assert tiers == {"facialexpr_tier": ["eye_brows:FU"], "head_tier": ["head_movement:NB"],
                     "eyegaze_tier": ["eye_gaze:AD"], "mouthing_tier": ["mouth_picture:waI"]}
    r = realize(signs, lang="en")
    assert len(r.warnings) == 1 and "shoulder_movement" in r.warnings[0] and "'TIRED'" in r.warnings[0]


def test_vendor_elements_warn_and_the_rest_plays():
    xml = ('<sigml><hamgestural_sign gloss="smile"><sign_nonmanual><mouthing_tier><mouthing_par>'
           '<avatar_morph name="smlc" amount="0.7"/></mouthing_par></mouthing_tier>'
           '<head_tier><head_par><head_movement movement="NU" amount="0.4"/><head_movement movement="SL"'
           ' amount="1.5"/></head_par></head_tier><facialexpr_tier><eye_gaze movement="LE" amount="0.6"/>'
           '</facialexpr_tier></sign_nonmanual></hamgestural_sign></sigml>')
    r = realize(read_sigml(xml))
    assert any("avatar_morph" in w for w in r.warnings) and any("'NU'" in w for w in r.warnings)
    faps = np.array([f.fap_values() for f in r.animation.frames])
    assert faps[:, 48].max() > 20_000       # SL at amount 1.5: head yaw to the left
    assert faps[:, 22].max() > 10_000       # eye_gaze LE (written with movement=): eyes left


@pytest.mark.parametrize("xml, message", [
    ("<sigml><hamgestural_sign", r"1:\d+: malformed XML"),
    ("<sigml>\n  <hamgestural_sign gloss='x'>\n</sigml>", r"3:\d+: malformed XML: mismatched tag"),
    ("<notsigml/>", r"1:1: root element is <notsigml>"),
    ("<sigml><hamgestural_sign><sign_nonmanual><head_tier><head_movement/></head_tier></sign_nonmanual>"
     "</hamgestural_sign></sigml>", r"1:\d+: <head_movement> needs attribute 'movement'"),
    ("<sigml><hamgestural_sign><sign_nonmanual><head_tier><head_movement movement='NO' speed='0'/>"
     "</head_tier></sign_nonmanual></hamgestural_sign></sigml>", r"<head_movement> speed='0'"),
    ("<sigml><hamgestural_sign duration='nan'/></sigml>", r"<hamgestural_sign> duration='nan'"),
    ("", r"1:1: malformed XML|empty document"),
])
def test_malformed_sigml_gets_one_line_with_line_and_column(xml, message):
    with pytest.raises(FileFormatError, match=message) as e:
        read_sigml(xml, path="x.sigml")
    assert "\n" not in str(e.value) and str(e.value).startswith("x.sigml: ")


def test_an_unknown_declared_encoding_is_one_line_not_a_lookup_error():
    """Found by the fuzzer below: expat asks Python for the declared codec, which raised LookupError."""
    with pytest.raises(FileFormatError, match=r"1:1: malformed XML: the declaration's unknown encoding: u-tf-8"):
        read_sigml(b'<?xml version="1.0" encoding="u-tf-8"?><sigml/>', path="x.sigml")


@pytest.mark.parametrize("xml", [
    '<?xml version="1.0"?><!DOCTYPE lolz [<!ENTITY lol "lol"><!ENTITY lol2 "&lol;&lol;&lol;">]>'
    '<sigml>&lol2;</sigml>',
    '<?xml version="1.0"?><!DOCTYPE x [<!ENTITY xxe SYSTEM "file:///etc/passwd">]><sigml>&xxe;</sigml>',
    '<!DOCTYPE sigml SYSTEM "http://127.0.0.1:9/sigml.dtd"><sigml/>',
])
def test_entities_and_dtds_are_refused(xml):
    with pytest.raises(FileFormatError, match="DOCTYPE"):
        read_sigml(xml)


def test_files_must_be_regular(tmp_path):
    with pytest.raises(FileFormatError, match="No such file"):
        load_sigml(tmp_path / "none.sigml")
    with pytest.raises(FileFormatError, match="not a regular file"):
        load_sigml(tmp_path)


SEED = (DATA / "tiers_gestural.sigml").read_bytes()


@settings(max_examples=300, deadline=None)
@given(st.data())
def test_fuzzed_sigml_reads_or_fails_with_a_file_format_error(data):
    cut = data.draw(st.integers(0, len(SEED)))
    junk = data.draw(st.binary(max_size=40))
    where = data.draw(st.integers(0, len(SEED)))
    blob = SEED[:where] + junk + SEED[where:cut] if data.draw(st.booleans()) else SEED[:cut] + junk
    try:
        signs = read_sigml(blob)
    except FileFormatError as e:
        assert "\n" not in str(e)
        return
    realize(signs, sign_duration_s=0.3, fps=10)   # whatever parses must also play
