"""Czech G2P: the rule table in tests/data/frontend/czech_rules.tsv, errors, lenient mode."""
from __future__ import annotations

import warnings
from pathlib import Path

import pytest

from fapstream.frontend import UnknownCharacterError, UnknownCharacterWarning, text_to_phones
from fapstream.frontend.czech import phrase_phones, word_phones
from fapstream.phones import inventory

DATA = Path(__file__).resolve().parents[1] / "data" / "frontend"


def _rules() -> list[tuple[str, str, str]]:
    rows = []
    for line in (DATA / "czech_rules.tsv").read_text(encoding="utf-8").splitlines():
        if line.startswith("#") or not line.strip():
            continue
        text, expected, rule = line.split("\t")
        rows.append((text, expected, rule))
    return rows


RULES = _rules()


def test_table_is_large_enough():
    assert len(RULES) >= 150


@pytest.mark.parametrize("text,expected,rule", RULES, ids=[r[0] for r in RULES])
def test_rule_table(text, expected, rule):
    phones = text_to_phones(text, "cs")
    assert phones[0] == "$" and phones[-1] == "$"
    assert " ".join(phones[1:-1]) == expected, rule


def test_every_output_symbol_is_in_the_inventory():
    known = set(inventory("cs"))
    for text, _, _ in RULES:
        assert set(text_to_phones(text, "cs")) <= known


def test_rules_cross_word_boundaries_but_not_phrases():
    # voicing crosses a word boundary inside a phrase ...
    assert phrase_phones(["pes", "byl"])[:3] == ["p", "e", "z"]
    # ... but a comma ends the phrase: final devoicing, no assimilation to "byl"
    assert text_to_phones("pes, byl") == "$ p e s # b i l $".split()


def test_word_phones_are_underlying_forms():
    # word rules only: no final devoicing, no glottal stop before the initial vowel
    assert word_phones("led") == ["l", "e", "d"]
    assert word_phones("oko") == ["o", "k", "o"]


def test_unknown_characters_are_named():
    with pytest.raises(UnknownCharacterError, match=r"'ø' \(U\+00F8"):
        text_to_phones("Søren je tu")
    with pytest.raises(UnknownCharacterError, match="'#'"):
        text_to_phones("ahoj # světe")


def test_lenient_drops_with_warning():
    with pytest.warns(UnknownCharacterWarning, match="'ø'"):
        phones = text_to_phones("Søren", lenient=True)
    assert phones == "$ s r e n $".split()


def test_no_words_and_unknown_language():
    with pytest.raises(ValueError, match="no words"):
        text_to_phones(" , . ")
    with pytest.raises(ValueError, match="unknown language 'de'"):
        text_to_phones("Hallo", "de")


def test_number_out_of_range():
    with pytest.raises(ValueError, match="outside 0"):
        text_to_phones("1234567890")


def test_lenient_without_problems_does_not_warn():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        text_to_phones("Dobrý den", lenient=True)
