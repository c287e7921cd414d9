"""Head turns (FAPs 48-50) through the tiled map (issue 18) against the exact full warp.

``render`` resamples a turned head through the piecewise-affine map evaluated at
tile corners (Pillow's MESH transform) and warps the triangles speech moved
exactly on top; ``render(..., static_eps_px=-1)`` warps every triangle exactly.
Stated tolerance, per frame, on 0..255 RGB: mean absolute difference <= 0.5,
99th percentile <= 4, and at most 0.5 % of pixels off by more than 8 (those are
pixels on a triangle edge that the two rasterisations assign differently, on the
drawn outline).
"""
from __future__ import annotations

import numpy as np
import pytest

from fapstream.renderers.cartoon2d import face as face_mod

from .conftest import fap_vector

SPEECH = {3: 400, 4: -80, 5: 120, 6: 60, 7: 60, 19: 500, 20: 500}
TURNS = [{49: 3000, 50: 4000}, {48: 500, 49: -2000}, {50: -5000}, {48: -800, 49: 6000, 50: 3000}]


@pytest.mark.parametrize("turn", TURNS)
def test_turned_head_matches_the_exact_warp(face, turn):
    f = fap_vector({**SPEECH, **turn})
    tiled = face.render(f).astype(np.int16)
    exact = face.render(f, static_eps_px=-1).astype(np.int16)
    d = np.abs(tiled - exact).max(axis=2)
    assert d.mean() <= 0.5, d.mean()
    assert np.percentile(d, 99) <= 4
    assert np.mean(d > 8) <= 0.005
    # and the head really turned: the frame differs from the unturned one
    assert np.mean(np.abs(exact - face.render(fap_vector(SPEECH)).astype(np.int16)).max(axis=2) > 8) > 0.01


def test_turned_head_keeps_the_cavity(default_face):
    f = fap_vector({3: 900, 4: -100, 5: 300, 49: 2000, 50: 2500})
    default_face.render(f)
    tiled = default_face.last_cavity.copy()
    default_face.render(f, static_eps_px=-1)
    exact = default_face.last_cavity
    assert len(tiled) and abs(len(tiled) - len(exact)) <= 0.02 * len(exact)


def test_fast_mesh_call_is_pillows_public_mesh(astronaut_face):
    # the per-tile loop calls Pillow's image core directly; it must give what
    # Image.transform(MESH) gives, pixel for pixel
    from PIL import Image

    rng = np.random.default_rng(3)
    pil = Image.fromarray(astronaut_face.image)
    xs = np.arange(0, 513, 32)
    boxes = np.array([(x, y, x + 32, y + 32) for y in xs[:-1] for x in xs[:-1]])
    corners = np.stack([boxes[:, [0, 1]], boxes[:, [0, 3]], boxes[:, [2, 3]], boxes[:, [2, 1]]], 1)
    quads = (corners + rng.normal(0, 3, corners.shape)).reshape(-1, 8)
    keep = rng.random(len(boxes)) < 0.7
    fast = face_mod._mesh_transform(pil, boxes[keep], quads[keep], base=pil)
    public = face_mod._mesh_transform(pil, boxes[keep], quads[keep], base=pil, public=True)
    assert np.array_equal(np.asarray(fast), np.asarray(public))
    assert not np.array_equal(np.asarray(fast), astronaut_face.image)


def test_flat_tiles_are_filled_with_exactly_what_pillow_would_resample(default_face, monkeypatch):
    # a tile whose source is one flat colour is filled instead of resampled (issue 18): the
    # frame must be pixel-identical to resampling every tile, and the default cartoon's
    # flat fills must actually take that path
    f = fap_vector({**SPEECH, 49: 3000, 50: 4000})
    calls = []
    real = type(default_face)._flat_source

    def spy(self, quads):
        flat = real(self, quads)
        calls.append(int(flat.sum()))
        return flat

    monkeypatch.setattr(type(default_face), "_flat_source", spy)
    filled = default_face.render(f)
    assert calls and calls[-1] > 100, calls
    monkeypatch.setattr(type(default_face), "_flat_source", lambda self, q: np.zeros(len(q), dtype=bool))
    assert np.array_equal(default_face.render(f), filled)
