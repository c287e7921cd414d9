"""Pixel checks on small label renders of both faces (renderers/spline_rig/pixels.py).

Each pixel of a label render names what it shows (background, skin, lip, mouth
interior, teeth, tongue, eye), so the checks count pixels of a class instead of
thresholding shaded colours, which lighting would move. Why each metric is robust:

* holes: background pixels *enclosed* by the silhouette (binary hole filling);
  the background around the head never counts, a see-through gap always does;
* mouth width: the span of image columns holding >= 2 lip/interior pixels, so
  one stray pixel cannot widen it;
* inner-mouth area: interior + teeth + tongue pixels in the mouth view;
* interior outside the hull: interior pixels more than 1.5 px outside the convex
  hull of the posed outer-lip feature points projected with the camera;
* closed lips: interior pixels at the p target, <= 3 (a 1-px sliver where the
  touching lips meet the midline at 240x180 is rasterisation, not an opening);
* tongue tip at /l/: tongue pixels in the mouth view.

Poses are the Czech phones' articulatory targets mapped with the producer's gains.
"""
from __future__ import annotations

import numpy as np
import pytest

from fapstream.renderers.spline_rig import pixels as P
from fapstream.renderers.spline_rig.sheet import phone_faps

SIZE = (240, 180)
LIP_FPS = ("8.4", "8.6", "8.1", "8.5", "8.3", "8.7", "8.2", "8.8")
DRIVERS = ("default/rig", "ict/rig", "ict/arkit")


@pytest.fixture(scope="module", params=DRIVERS)
def driver(request):
    from fapstream.renderers.spline_rig.sheet import driver_for
    face, drive = request.param.split("/")
    return request.param, driver_for(face, drive)


@pytest.fixture(scope="module")
def mouth(driver):
    name, d = driver
    lv = P.LabelView(d, "mouth", SIZE)
    out = {}
    for ph in (None, "a", "e", "i", "u", "p", "l"):
        f = phone_faps(ph)
        labels = lv.render(f)
        fpp = d.feature_point_positions(d.deform(f))
        out[ph] = (labels, lv.project(np.array([fpp[k] for k in LIP_FPS])))
    lv.close()
    return name, out


@pytest.mark.parametrize("view", ["front", "three-quarter"])
def test_no_background_inside_the_head(driver, view):
    name, d = driver
    lv = P.LabelView(d, view, SIZE)
    try:
        for ph in (None, "a", "u"):
            assert P.holes(lv.render(phone_faps(ph))) == 0, (name, view, ph)
    finally:
        lv.close()


def test_no_mouth_interior_outside_the_lip_hull(mouth):
    name, out = mouth
    for ph, (labels, hull) in out.items():
        assert P.interior_outside_hull(labels, hull) == 0, (name, ph)


def test_inner_mouth_area_a_over_e_over_i(mouth):
    name, out = mouth
    a, e, i = (P.interior_px(out[p][0]) for p in ("a", "e", "i"))
    assert a > e > i > 0, (name, a, e, i)


def test_closed_lips_at_p_b_m(mouth):
    name, out = mouth
    assert P.interior_px(out["p"][0]) <= 3, name


def test_rounded_u_is_at_most_three_quarters_of_rest_width(mouth, request):
    name, out = mouth
    if name == "ict/arkit":
        request.applymarker(pytest.mark.xfail(strict=True, reason=(
            "ICT's own shapes: the fitted table's /u/ is 0.99 of the rest width (mouthPucker 0.13, funnel 0.09); "
            "its rounding shapes both at full weight, at /u/'s jaw, are 0.76 "
            "(test_ict_rounding_shapes_at_the_u_jaw_stay_above_three_quarters) - issue 16 note")))
    w_u, w_rest = P.mouth_width_px(out["u"][0]), P.mouth_width_px(out[None][0])
    assert w_u <= 0.75 * w_rest, (name, w_u, w_rest)


def test_ict_rounding_shapes_at_the_u_jaw_stay_above_three_quarters():
    """Why the /u/ check fails on ICT's ARKit path: its rounding shapes, mouthPucker and
    mouthFunnel, both at full weight (far more than any /u/ asks), with the jawOpen the fitted
    table gives /u/ (0.06), leave the mouth 0.76 of its rest width at 240x180. Only with the
    jaw opened as for /a/ (jawOpen 0.2, 0.74) or with shapes that are no /u/ (mouthLeft and
    mouthRight together squeeze the lips sideways) does it go below 0.75."""
    from fapstream.renderers.spline_rig.sheet import driver_for
    af = driver_for("ict", "arkit")
    lv = P.LabelView(af, "mouth", SIZE)
    try:
        rest = P.mouth_width_px(lv.render(np.zeros(68)))
        shapes = list(af.table.shapes)
        w = np.zeros(len(shapes))
        w[[shapes.index("mouthPucker"), shapes.index("mouthFunnel")]] = 1.0
        jaw = shapes.index("jawOpen")
        w[jaw] = af.arkit_weights(phone_faps("u"))[jaw]
        assert 0.0 < w[jaw] < 0.15
        posed = af.pose_weights(af.to_ict @ w)
        af.deform = lambda _fap: posed          # this instance only: draw the shapes as they are
        narrowest = P.mouth_width_px(lv.render(np.zeros(68))) / rest
    finally:
        lv.close()
    assert 0.75 < narrowest < 0.8, narrowest


def test_tongue_tip_visible_at_l(mouth):
    name, out = mouth
    assert P.class_px(out["l"][0], "tongue") >= 20, name
