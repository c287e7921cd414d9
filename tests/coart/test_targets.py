"""The knowledge-set target table: coverage, viseme-group consistency, phonetics."""
from __future__ import annotations

import itertools

import numpy as np
import pytest

from fapstream.artic import ARTIC_PARAMS, LIP_PARAMS, PARAM_RANGES
from fapstream.coart import targets as tg
from fapstream.phones import inventory


@pytest.mark.parametrize("lang", ["cs", "en"])
def test_every_phone_has_in_range_targets(lang):
    table = tg.table(lang)
    assert list(table) == list(inventory(lang))
    for ph, row in table.items():
        assert list(row) == list(ARTIC_PARAMS)
        for p, v in row.items():
            lo, hi = PARAM_RANGES[p]
            assert lo <= v <= hi, (ph, p, v)


def test_czech_viseme_groups_share_lip_targets_and_differ_between_groups():
    lips = lambda ph: np.array([tg.target("cs", ph)[p] for p in LIP_PARAMS])
    for group in tg.CS_VISEME_GROUPS:
        for a, b in itertools.combinations(group, 2):
            assert np.abs(lips(a) - lips(b)).max() < 0.05, (a, b)
    reps = [g[0] for g in tg.CS_VISEME_GROUPS]
    for a, b in itertools.combinations(reps, 2):
        assert np.abs(lips(a) - lips(b)).max() > 0.04, (a, b)


def test_tongue_differs_where_the_tongue_does():
    t = lambda ph, p: tg.target("cs", ph)[p]
    for ph in "tdnl":
        assert t(ph, "tongue_tip_height") > 0.5
    for ph in "kg":
        assert t(ph, "tongue_body_height") > 0.5 and t(ph, "tongue_body_advance") < -0.3
    for ph in "iIeE":
        assert t(ph, "tongue_body_advance") > 0.2 and t(ph, "tongue_body_height") > 0.2
    for ph in "uUo":
        assert t(ph, "tongue_body_advance") < -0.3
    assert t("i", "tongue_body_height") > t("e", "tongue_body_height") > t("a", "tongue_body_height")
    # within a lip group the tongue can differ (t vs ň)
    assert t("t", "tongue_body_height") != t("~", "tongue_body_height")


@pytest.mark.parametrize("lang,closure,tuck", [("cs", "pbm", "fv"), ("en", ["P", "B", "M"], ["F", "V"])])
def test_rules_and_their_targets(lang, closure, tuck):
    for ph in closure:
        assert tg.rule(lang, ph) == "closure" and tg.target(lang, ph)["lip_open"] < 0
    for ph in tuck:
        assert tg.rule(lang, ph) == "tuck"
        assert tg.target(lang, ph)["lower_lip_tuck"] > 0.5 and tg.target(lang, ph)["lip_open"] > 0
    assert tg.rule(lang, "$") == "neutral" and tg.rule(lang, "#") is None
    assert all(v == 0 for v in tg.target(lang, "$").values())


def test_unknown_phone_and_language_are_named():
    with pytest.raises(KeyError, match="phone 'X'"):
        tg.target("cs", "X")
    with pytest.raises(KeyError, match="'de'"):
        tg.target("de", "a")
