"""The MPEG-4 model as data: table shape, lookups, FAPU rules."""
import warnings

import pytest

from fapstream import fap as F


def test_table_has_68_rows_numbered_in_order():
    assert len(F.FAPS) == 68
    assert all(row.number == i + 1 for i, row in enumerate(F.FAPS))
    assert len({row.name for row in F.FAPS}) == 68


@pytest.mark.parametrize("n,name,unit,bidir,direction,fp", [
    (3, "open_jaw", "MNS", False, "down", "2.1"),
    (6, "stretch_l_cornerlip", "MW", True, "left", "2.4"),
    (19, "close_t_l_eyelid", "IRISD", True, "down", "3.1"),
    (23, "yaw_l_eyeball", "AU", True, "left", "3.5"),
    (37, "squeeze_l_eyebrow", "ES", True, "right", "4.1"),
    (47, "tongue_roll", "AU", False, "concave upward", "6.3"),
    (49, "head_yaw", "AU", True, "left", "7.1"),
    (68, "pull_r_ear", "ENS", True, "right", "10.4"),
])
def test_rows_match_reference(n, name, unit, bidir, direction, fp):
    row = F.fap(n)
    assert (row.name, row.unit, row.bidirectional, row.direction, row.fp) == (name, unit, bidir, direction, fp)
    assert F.fap(name) is row


def test_units_cover_the_fapu_table():
    by_unit = {}
    for row in F.FAPS[2:]:
        by_unit.setdefault(row.unit, []).append(row.number)
    assert by_unit["MW"] == [6, 7, 15, 43, 45, 53, 54]
    assert by_unit["IRISD"] == [19, 20, 21, 22, 29, 30]
    assert by_unit["ES"] == [27, 28, 37, 38, 39, 40]
    assert by_unit["AU"] == [23, 24, 25, 26, 47, 48, 49, 50]


def test_lookup_by_alias_and_case():
    assert F.fap("Open_jaw").number == 3
    assert F.fap("lower_b_lip_lm").number == 10
    assert F.fap("thrust_r_eyebal").number == 28
    with pytest.raises(KeyError, match="unknown FAP name 'nope'"):
        F.fap("nope")
    with pytest.raises(KeyError, match="outside 1..68"):
        F.fap(69)


def test_feature_points_groups_and_reverse_lookup():
    assert len(F.FEATURE_POINTS) == 84
    assert F.feature_point("2.1").faps == (3, 14, 15)
    assert 47 in F.feature_point("6.4").faps
    assert F.feature_point("3.7").source == "candide3"
    with pytest.raises(KeyError, match="12.1"):
        F.feature_point("12.1")


def test_visemes_and_expressions():
    assert [v[0] for v in F.VISEMES] == list(range(15))
    assert F.VISEMES[1][1] == "PP"
    assert [e[1] for e in F.EXPRESSIONS] == ["neutral", "joy", "sadness", "anger", "fear", "disgust", "surprise"]


def test_compute_fapu_from_points():
    pts = {"8.3": (25, 0, 0), "8.4": (-25, 0, 0), "9.15": (0, 10, 0), "2.2": (0, -20, 0),
           "3.5": (34.5, 61, 0), "3.6": (-34.5, 61, 0), "3.1": (34, 69, 0), "3.3": (34, 53, 0)}
    fapu = F.compute_fapu(pts)
    assert fapu["MW"] == pytest.approx(50 / 1024)
    assert fapu["MNS"] == pytest.approx(30 / 1024)
    assert fapu["ENS"] == pytest.approx(51 / 1024)
    assert fapu["ES"] == pytest.approx(69 / 1024)
    assert fapu["IRISD"] == pytest.approx(16 / 1024)
    assert fapu["AU"] == 1e-5
    del pts["9.15"]
    with pytest.raises(KeyError, match="needs feature point 9.15"):
        F.compute_fapu(pts)


def test_fapu_rejects_inverted_face():
    pts = {"8.3": (-25, 0, 0), "8.4": (25, 0, 0), "9.15": (0, 10, 0), "2.2": (0, -20, 0),
           "3.5": (34.5, 61, 0), "3.6": (-34.5, 61, 0), "3.1": (34, 69, 0), "3.3": (34, 53, 0)}
    with pytest.raises(ValueError, match="MW0"):
        F.compute_fapu(pts)


def test_range_check_warns_never_raises():
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        F.check_range(3, 10**6, where="x.fap:7")
        F.check_range(3, 100)
    assert len(caught) == 1 and "x.fap:7: fap 3 (open_jaw)" in str(caught[0].message)
