"""Newcomer QA: the unknown-character error names advice that works (it said "use lenient",
which is neither a flag nor an argument name)."""
from __future__ import annotations

from fapstream.cli import main


def test_unknown_character_advice_is_a_real_option(capsys):
    assert main(["phonemes", "Ahoj Søren"]) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "'ø' (U+00F8 LATIN SMALL LETTER O WITH STROKE)" in err
    assert "lenient=True" in err and "'fapstream phonemes --lenient'" in err
    assert main(["phonemes", "--lenient", "Ahoj Søren"]) == 0     # following the advice works
    out = capsys.readouterr()
    assert out.out == "$ ? a h o j s r e n $\n"                  # glottal stop, ø dropped
    assert "dropped characters" in out.err


def test_espeak_r_and_rz_agree_with_the_rules():
    """espeak-ng's cs voice writes plain r as "R" and every ř as "R^"; they were read as ř and
    voiceless ř, so `--engine espeak` turned "Dobrý den" into "d o b R I ..." (ř)."""
    from fapstream.frontend import text_to_utterance

    words = ["Dobrý den", "ruka", "bratr", "řeka", "moře", "Dvořák", "tři auta", "keř", "hořký", "přes"]
    for text in words:
        espeak = [s.phone for s in text_to_utterance(text, lang="cs", engine="espeak").segments]
        rules = [s.phone for s in text_to_utterance(text, lang="cs").segments]
        assert espeak == rules, text
