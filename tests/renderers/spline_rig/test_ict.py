"""The ICT-FaceKit face: the shipped copy, the importer on the real model, feature points,
what the jaw, lids, eyes and tongue do on both drivers, and the fitted FAP -> ARKit table."""
from __future__ import annotations

import json

import numpy as np
import pytest

from fapstream.renderers.spline_rig import Rig, load_face
from fapstream.renderers.spline_rig.ict import ICT_DIR, ICT_SHAPES, import_ict, load_expressions


@pytest.fixture(scope="module")
def ict():
    return load_face("ict")


@pytest.fixture(scope="module")
def ict_rig(ict):
    return Rig(ict)


@pytest.fixture(scope="module")
def arkit(ict, ict_rig):
    from fapstream.renderers.spline_rig.arkit_face import ArkitFace
    return ArkitFace(ict, rig=ict_rig)


def _fap(**kv):
    from fapstream.fap import fap
    f = np.zeros(68)
    for name, v in kv.items():
        f[fap(name).index] = v
    return f


def test_shipped_copy_fits_8_mb_keeps_the_mit_notice_and_loads_by_name(ict):
    size = sum(p.stat().st_size for p in ICT_DIR.iterdir())
    assert size <= 8 * 1024 * 1024
    lic = (ICT_DIR / "LICENSE").read_text()
    assert "MIT" in lic and "USC Institute for Creative Technologies" in lic
    assert "LICENSE" in json.loads((ICT_DIR / "face.json").read_text())["license"]
    assert ict.n_vertices > 25000
    ex = load_expressions(ict)
    assert ex.names == ICT_SHAPES  # all 55, stored sparse
    V, _ = ict.meshes["skin"]
    assert V.dtype == np.float32


def test_import_of_the_real_model_gives_the_shipped_face(conformance, tmp_path):
    out = import_ict(conformance / "faces" / "ict-facekit", tmp_path / "ict")
    a = json.loads((out / "face.json").read_text())
    b = json.loads((ICT_DIR / "face.json").read_text())
    assert a == b
    za, zb = np.load(out / "expressions.npz"), np.load(ICT_DIR / "expressions.npz")
    assert sorted(za.files) == sorted(zb.files)
    for k in za.files[:40]:
        np.testing.assert_array_equal(za[k], zb[k])


def test_import_names_what_is_missing(tmp_path):
    from fapstream.errors import FileFormatError
    with pytest.raises(FileFormatError, match="generic_neutral_mesh"):
        import_ict(tmp_path, tmp_path / "out")


def test_feature_points_and_fapu_are_where_anatomy_puts_them(ict):
    fp = {k: np.asarray(v) for k, v in ict.feature_points.items()}
    # mirror pairs and the midline
    for l_, r in (("8.3", "8.4"), ("2.4", "2.5"), ("3.5", "3.6"), ("4.1", "4.2"), ("3.1", "3.2")):
        assert fp[l_][0] > 0 > fp[r][0]
        np.testing.assert_allclose(fp[l_] * [-1, 1, 1], fp[r], atol=2e-4)
    for k in ("2.1", "2.2", "2.3", "8.1", "8.2", "9.15", "9.3", "6.1"):
        assert abs(fp[k][0]) < 1e-4, k
    # top to bottom: brows, eyes, nose bottom, upper lip, lower lip, chin
    ys = [fp[k][1] for k in ("4.3", "3.1", "3.5", "3.3", "9.15", "8.1", "2.2", "2.3", "8.2", "2.10", "2.1")]
    assert ys == sorted(ys, reverse=True)
    # the tongue tip is behind the lower incisors and in front of the tongue centre
    lt = ict.meshes["lower_teeth"][0]
    assert fp["6.2"][2] < fp["6.1"][2] < lt[np.abs(lt[:, 0]) < 0.004, 2].max()
    # FAPU in metres: a 5 cm mouth, 2 cm nose-to-mouth, ~6 cm between the pupils
    assert 0.045 < ict.fapu["MW"] * 1024 < 0.056
    assert 0.015 < ict.fapu["MNS"] * 1024 < 0.03
    assert 0.055 < ict.fapu["ES"] * 1024 < 0.068
    assert 0.008 < ict.fapu["IRISD"] * 1024 < 0.016
    assert set(ict.disabled_faps) == {65, 66, 67, 68}   # the ears are skin without feature points


def test_jaw_carries_lower_teeth_gums_and_tongue_not_the_upper_teeth(ict, ict_rig, arkit):
    for driver, f in ((ict_rig, _fap(open_jaw=500)), (arkit, _fap(open_jaw=500))):
        posed = driver.deform(f)
        rest = {k: v for k, (v, _) in ict.meshes.items()}
        moved = {k: np.linalg.norm(posed[k] - rest[k], axis=1) for k in rest}
        assert moved["upper_teeth"].max() < 1e-4, driver
        assert moved["lower_teeth"].min() > 2e-3, driver
        assert np.median(moved["tongue"]) > 2e-3, driver      # lower gums and tongue
        assert moved["palate"].max() < 1e-3, driver


def test_lower_teeth_move_rigidly_about_the_fitted_pivot(ict, ict_rig):
    V0 = ict.meshes["lower_teeth"][0].astype(float)
    V1 = ict_rig.deform(_fap(open_jaw=600))["lower_teeth"].astype(float)
    d0 = np.linalg.norm(V0[:, None] - V0[None, ::97], axis=2)
    d1 = np.linalg.norm(V1[:, None] - V1[None, ::97], axis=2)
    assert np.abs(d0 - d1).max() < 1e-5     # distances kept: a rigid motion


def test_eyelids_close_on_blinks_on_both_drivers(ict, ict_rig, arkit):
    gap0 = ict.feature_points["3.1"][1] - ict.feature_points["3.3"][1]
    p = ict_rig.feature_point_positions(ict_rig.deform(_fap(close_t_l_eyelid=1024, close_b_l_eyelid=0)))
    assert p["3.1"][1] - p["3.3"][1] < 0.35 * gap0
    w = dict.fromkeys(load_expressions(ict).names, 0.0)
    w["eyeBlink_L"] = 1.0
    posed = arkit.pose_weights(w)
    up, lo = ict.fp_vertex["3.1"][1], ict.fp_vertex["3.3"][1]
    assert posed["skin"][up][1] - posed["skin"][lo][1] < 0.2 * gap0
    # the lashes follow the lid on the rig too
    assert np.abs(ict_rig.deform(_fap(close_t_l_eyelid=1024))["lashes_l"] - ict.meshes["lashes_l"][0]).max() > 1e-3


def test_eyeballs_turn_with_gaze_and_tongue_faps_move_the_tongue(ict, ict_rig, arkit):
    for driver in (ict_rig, arkit):
        e = driver.deform(_fap(yaw_l_eyeball=20000))["eye_l"]
        pole = e[ict.fp_vertex["3.5"][1]]
        assert pole[0] - ict.feature_points["3.5"][0] > 1e-3      # + yaw looks to the face's left
        t = driver.deform(_fap(raise_tongue_tip=300))["tongue"]
        tip = ict.fp_vertex["6.1"][1]
        assert t[tip][1] - ict.meshes["tongue"][0][tip][1] > 2e-3


def test_fitted_table_residuals_are_as_documented(arkit, ict_rig):
    """Recompute three FAPs of arkit_fit.json through the shipped table (the full re-fit is
    test_refit_reproduces_the_shipped_table, marked slow)."""
    from pathlib import Path

    from fapstream.renderers.spline_rig.arkit_fit import _moved, _moving_rows, _rms_mm
    from fapstream.schemas import __file__ as schemas_init  # noqa: F401  (the shipped package data)
    rep = json.loads((Path(schemas_init).parent / "mappings" / "arkit_fit.json").read_text())
    for lang in ("cs", "en"):
        sp = rep["speech"][lang]
        # a fixed point: refitting from the shipped table changes the mouth RMS by < 2 %, and
        # it stays far below the knowledge-set estimates' 5.45 / 5.56 mm (docs/faces.md)
        assert sp["mouth_rms_mm"] <= 1.02 * sp["mouth_rms_mm_table_before"], lang
        assert sp["mouth_rms_mm"] < 2.5, lang
    for n in (3, 19, 52):
        d = rep["per_fap"][str(n)]
        f = np.zeros(68)
        f[n - 1] = d["amplitude"]
        rows = _moving_rows(arkit, np.array([f]))
        for m in arkit.eye_meshes:
            rows.pop(m, None)
        pa, pb = ict_rig.deform(f), arkit.deform(f)
        r = _rms_mm(pa, pb, _moved(pa, pb, arkit._rest, rows))
        assert r == pytest.approx(d["+"]["residual_mm"], abs=0.35), n


@pytest.mark.slow
def test_refit_reproduces_the_shipped_table():
    import subprocess
    import sys
    from pathlib import Path
    root = next(p for p in Path(__file__).resolve().parents if (p / "scripts" / "fit_arkit_table.py").is_file())
    script = root / "scripts" / "fit_arkit_table.py"
    r = subprocess.run([sys.executable, str(script), "--check"], capture_output=True, text=True, timeout=900)
    assert r.returncode == 0, r.stdout + r.stderr


def test_cli_face_info_import_and_sheet(tmp_path, capsys):
    from fapstream.cli import main
    assert main(["face", "info", "ict", "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert info["vertices"] == 25959 and "6.1" in info["feature_points"]
    assert main(["face", "import-ict", str(tmp_path), "-o", str(tmp_path / "out")]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "generic_neutral_mesh" in err[0]
    assert main(["face", "sheet", "--face", "default", "--drive", "arkit", "-o", str(tmp_path / "s.png")]) == 1
    assert "no expression shapes" in capsys.readouterr().err
    out = tmp_path / "sheet.png"
    assert main(["face", "sheet", "--face", "ict", "--drive", "arkit", "--cell", "64x48", "-o", str(out)]) == 0
    import imageio.v3 as iio
    img = iio.imread(out)
    assert img.shape[0] >= 3 * 48 and img.shape[1] >= 10 * 64 and img.std() > 10


def test_arkit_face_renderer_is_a_base_consumer_that_renders_speech(tmp_path):
    from fapstream.consumer import feed, get_consumer
    from fapstream.consumers import BaseConsumer, ConsumerStateError
    from fapstream.synth import synthesize
    r = get_consumer("arkit_face", output=tmp_path / "frames", size=(96, 72), view="mouth")
    assert isinstance(r, BaseConsumer)
    with pytest.raises(ConsumerStateError, match="apply\\(\\) before open\\(\\)"):
        r.apply(synthesize("Ahoj", lang="cs", fps=25).frames[0])
    n = feed(r, synthesize("Ahoj", lang="cs", fps=25).messages())
    r.close()
    pngs = sorted((tmp_path / "frames").glob("frame_*.png"))
    assert n > 5 and len(pngs) >= n - 1
    import imageio.v3 as iio
    a, b = iio.imread(pngs[0]), iio.imread(pngs[len(pngs) // 2])
    assert np.abs(a.astype(int) - b.astype(int)).max() > 30      # the mouth moved
