"""The deformation scheme on the default face: neutral, jaw, symmetry, continuity, cache."""
from __future__ import annotations

import numpy as np
import pytest

from fapstream.fap import FAPS, fap
from fapstream.renderers.spline_rig import Rig, load_face
from fapstream.renderers.spline_rig.bind import weights_of
from fapstream.renderers.spline_rig.face import Curve
from tests.renderers.spline_rig.helpers import artic_faps, mirror_index

# left/right FAP pairs with the same positive meaning on both sides (mirror images);
# 23/24 (eyeball yaw) are both "+ = left", so their mirror takes opposite values
PAIRS = [(6, 7), (8, 9), (10, 11), (12, 13), (19, 20), (21, 22), (25, 26), (27, 28),
         (31, 32), (33, 34), (35, 36), (37, 38), (39, 40), (41, 42), (53, 54), (55, 56),
         (57, 58), (59, 60), (61, 62), (65, 66), (67, 68)]


def test_neutral_is_exact(rig):
    out = rig.deform(np.zeros(68))
    for name, (V, _) in rig.face.meshes.items():
        assert np.array_equal(out[name], V), name


def test_neutral_is_exact_basic_scheme():
    r = Rig(scheme="basic")
    out = r.deform(np.zeros(68))
    assert all(np.array_equal(out[k], V) for k, (V, _) in r.face.meshes.items())


@pytest.mark.parametrize("v", [50, 300, 700, 1000])
def test_open_jaw_moves_chin_down_by_v_mns(rig, v):
    f = np.zeros(68)
    f[fap("open_jaw").index] = v
    p = rig.feature_point_positions(rig.deform(f))["2.1"]
    p0 = np.asarray(rig.face.feature_points["2.1"])
    want = v * rig.fapu["MNS"]
    assert (p0[1] - p[1]) == pytest.approx(want, rel=0.02)
    assert abs(p[0] - p0[0]) < 0.02 * want and abs(p[2] - p0[2]) < 0.1 * want


def test_jaw_carries_lower_teeth_not_upper(rig):
    f = np.zeros(68)
    f[2] = 600
    out = rig.deform(f)
    lt0, ut0 = rig.face.meshes["lower_teeth"][0], rig.face.meshes["upper_teeth"][0]
    assert np.array_equal(out["upper_teeth"], ut0)
    assert (lt0[:, 1] - out["lower_teeth"][:, 1]).min() > 0.5 * 600 * rig.fapu["MNS"]
    # the forehead and the neck base do not move
    V0 = rig.face.meshes["skin"][0]
    still = (V0[:, 1] > 0.03) | (V0[:, 1] < -0.15)
    assert np.abs(out["skin"][still] - V0[still]).max() < 1e-7


@pytest.mark.parametrize("pair", PAIRS, ids=lambda p: f"{p[0]}-{p[1]}")
def test_symmetric_pairs_give_mirror_meshes(rig, pair):
    left, right = pair
    unit = FAPS[left - 1].unit
    v = 300 if unit != "AU" else 20000
    f = np.zeros(68)
    f[left - 1] = v
    f[right - 1] = v
    _assert_mirror(rig, f)


def test_eyeball_yaw_pair_mirrors_with_opposite_values(rig):
    f = np.zeros(68)
    f[22], f[23] = 20000, -20000       # both "+ = left": opposite values look mirror-symmetric
    _assert_mirror(rig, f)
    g = np.zeros(68)
    g[22], g[23] = 20000, 20000        # same values: both look left, not a mirror image
    with pytest.raises(AssertionError):
        _assert_mirror(rig, g)


def _assert_mirror(rig, f):
    out = rig.deform(f)
    moved = max(np.abs(out[k] - rig.face.meshes[k][0]).max() for k in out)
    for name, (V0, _) in rig.face.meshes.items():
        if name in ("eye_l", "eye_r"):
            continue
        j = mirror_index(V0.astype(float))
        D = out[name].astype(float)
        err = np.abs(D * np.array([-1, 1, 1]) - D[j]).max()
        assert err < 1e-6 + 0.01 * moved, (name, err, moved)
    # the eyeballs are two meshes, mirror images of each other
    L, R = out["eye_l"].astype(float), out["eye_r"].astype(float)
    L0 = rig.face.meshes["eye_l"][0].astype(float)
    R0 = rig.face.meshes["eye_r"][0].astype(float)
    from scipy.spatial import cKDTree
    _, j = cKDTree(R0).query(L0 * np.array([-1, 1, 1]))
    assert np.abs(L * np.array([-1, 1, 1]) - R[j]).max() < 1e-6 + 0.01 * max(moved, 1e-3)
    assert moved > 0


@pytest.mark.parametrize("fap_no", [4, 5, 53, 59, 31, 33, 39, 19, 63])
def test_deformation_is_continuous_across_zone_edges(rig, fap_no):
    """Neighbouring vertices never move apart by more than the falloff's slope allows."""
    f = np.zeros(68)
    f[fap_no - 1] = 400
    jump_ext = _max_edge_jump(rig, f)
    assert jump_ext < 2.5, jump_ext
    edge_ext = _zone_edge_step(rig, f)
    assert edge_ext < 0.05, edge_ext
    # the seed's scheme (no w_f) leaves a jump of w_o(r) dS at the zone edge: the test can fail
    if fap_no in (53, 33, 39, 63):
        edge_basic = _zone_edge_step(_basic_rig(), f)
        assert edge_basic > 4 * edge_ext and edge_basic > 0.1, (edge_basic, edge_ext)


def test_ramp_moves_every_vertex_smoothly(rig):
    """A FAP ramp in small steps moves no vertex by more than a bound per step (no pops)."""
    steps = np.linspace(0, 600, 13)
    prev = None
    bound = 0.0
    for v in steps:
        f = np.zeros(68)
        f[52] = v    # stretch_l_cornerlip_o
        f[2] = v / 2
        cur = rig.deform(f)["skin"].astype(float)
        if prev is not None:
            step = np.linalg.norm(cur - prev, axis=1).max()
            bound = max(bound, step)
        prev = cur
    per_step = 50 * max(rig.fapu["MW"], rig.fapu["MNS"])   # 50 FAPU per step
    assert bound < 1.5 * per_step


_BASIC = []


def _basic_rig():
    if not _BASIC:
        _BASIC.append(Rig(scheme="basic"))
    return _BASIC[0]


def _zone_edge_step(rig, f):
    """Largest displacement step across the zone edges (vertex outside all zones vs inside), / max|d|."""
    V0 = rig.face.meshes["skin"][0].astype(float)
    F = rig.face.meshes["skin"][1]
    D = np.linalg.norm(rig.deform(f)["skin"].astype(float) - V0, axis=1)
    inside = np.diff(rig.binding.W["skin"].indptr) > 0
    e = np.concatenate([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]])
    cross = inside[e[:, 0]] != inside[e[:, 1]]
    return float(np.abs(D[e[cross, 0]] - D[e[cross, 1]]).max() / D.max())


def _max_edge_jump(rig, f):
    """max over skin edges of |d_i - d_j| / (|e_ij| max|d| / r_min): 1 = a linear ramp over r."""
    V0 = rig.face.meshes["skin"][0].astype(float)
    F = rig.face.meshes["skin"][1]
    D = rig.deform(f)["skin"].astype(float) - V0
    e = np.unique(np.sort(np.concatenate([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]]), axis=1), axis=0)
    # edges across the mouth and eye slits do not exist; edges between coincident vertices skipped
    le = np.linalg.norm(V0[e[:, 0]] - V0[e[:, 1]], axis=1)
    ok = le > 1e-5
    dd = np.linalg.norm(D[e[ok, 0]] - D[e[ok, 1]], axis=1)
    r_min = min(c.radius for c in rig.face.curves if c.mesh == "skin")
    scale = np.abs(D).max()
    return float((dd / le[ok]).max() * r_min / scale)


def test_weight_functions_vanish_at_the_zone_edge():
    c = Curve("t", "skin", ("2.1",), radius=0.02, c1=6.0, c2=3.0)
    d = np.array([0.0, 0.01, 0.02])
    num, wb = weights_of(c, d, "extended")
    assert num[0] == pytest.approx(1.0) and num[-1] == pytest.approx(0.0, abs=1e-12)
    num_b, _ = weights_of(c, d, "basic")
    assert num_b[-1] == 0.0 and num_b[1] > num[1]
    c2 = Curve("t", "skin", ("2.1",), radius=0.02, weight="cos2")
    assert weights_of(c2, d, "extended")[1][1] == pytest.approx(0.25)


@pytest.mark.parametrize("inner, outer, sign", [(4, 51, -1), (5, 52, 1)])
def test_lip_faps_move_their_feature_points(rig, inner, outer, sign):
    """Inner and outer lip FAPs together (as a producer drives them) move both FPs by v x MNS."""
    f = np.zeros(68)
    f[[inner - 1, outer - 1]] = 200
    p = rig.feature_point_positions(rig.deform(f))
    for n in (inner, outer):
        fp = FAPS[n - 1].fp
        dy = p[fp][1] - rig.face.feature_points[fp][1]
        assert sign * dy == pytest.approx(200 * rig.fapu["MNS"], rel=0.3), (n, dy)
    # alone, a FAP still moves its point the right way (overlapping zones share it)
    g = np.zeros(68)
    g[inner - 1] = 200
    fp = FAPS[inner - 1].fp
    assert sign * (rig.feature_point_positions(rig.deform(g))[fp][1] - rig.face.feature_points[fp][1]) > 0


def test_eyelid_closes_over_the_eyeball(rig):
    f = np.zeros(68)
    f[18] = 1024   # close_t_l_eyelid by one IRISD0: the upper lid reaches the lower one
    out = rig.deform(f)
    p = rig.feature_point_positions(out)
    gap = p["3.1"][1] - p["3.3"][1]
    assert gap < 0.15 * 1024 * rig.fapu["IRISD"]
    e = rig.face.eyes["left"]
    lid = out["skin"][rig.face.fp_vertex["3.1"][1]]
    assert np.linalg.norm(lid - np.asarray(e["center"])) >= e["radius"]


def test_head_rotation_turns_everything(rig):
    f = np.zeros(68)
    f[48] = 20000   # head_yaw + = left: the nose tip moves to +x
    out = rig.deform(f)
    p = rig.feature_point_positions(out)
    assert p["9.3"][0] > 0.01
    assert out["eye_l"][:, 2].mean() < rig.face.meshes["eye_l"][0][:, 2].mean()  # left eye swings back


def test_eyeball_rotation_moves_the_pupil(rig):
    f = np.zeros(68)
    f[22], f[24] = 20000, 20000    # yaw left (+x) and pitch down (-y)
    p = rig.feature_point_positions(rig.deform(f))["3.5"]
    p0 = rig.face.feature_points["3.5"]
    assert p[0] > p0[0] and p[1] < p0[1]


def test_pupil_dilation(rig):
    f = np.zeros(68)
    f[28] = 400    # dilate_l_pupil
    out = rig.deform(f)
    e = rig.face.eyes["left"]
    V0, V1 = rig.face.meshes["eye_l"][0], out["eye_l"]
    c = np.asarray(e["center"])
    th0 = np.arccos(np.clip((V0 - c)[:, 2] / np.linalg.norm(V0 - c, axis=1), -1, 1))
    ring = np.where(np.abs(th0 - e["pupil_angle"]) < 0.03)[0]
    grow = np.linalg.norm((V1 - c)[ring, :2], axis=1) - np.linalg.norm((V0 - c)[ring, :2], axis=1)
    assert grow.min() > 0.3 * 0.5 * 400 * rig.fapu["IRISD"]
    assert np.allclose(np.linalg.norm(V1 - c, axis=1), np.linalg.norm(V0 - c, axis=1), rtol=1e-5)
    assert np.array_equal(out["eye_r"], rig.face.meshes["eye_r"][0])


def test_tongue_faps_move_the_tongue(rig):
    f = np.zeros(68)
    f[43] = 400   # raise_tongue_tip
    out = rig.deform(f)
    p = rig.feature_point_positions(out)
    assert p["6.1"][1] - rig.face.feature_points["6.1"][1] == pytest.approx(400 * rig.fapu["MNS"], rel=0.3)
    f = np.zeros(68)
    f[46] = 20000  # tongue roll: sides up
    p = rig.feature_point_positions(rig.deform(f))
    assert p["6.3"][1] > rig.face.feature_points["6.3"][1]


def test_mapping_lip_closure_at_open_jaw(rig):
    """lip_open = 0 means touching lips at any jaw opening (the mapping and the rig agree)."""
    for jaw in (0.3, 0.6, 1.0):
        p = rig.feature_point_positions(rig.deform(artic_faps(jaw=jaw, lip_open=0.0)))
        gap = p["2.2"][1] - p["2.3"][1]
        assert abs(gap) < 0.03 * 1024 * rig.fapu["MNS"], (jaw, gap)
        for up, lo in (("2.6", "2.8"), ("2.7", "2.9")):
            assert abs(p[up][1] - p[lo][1]) < 0.08 * 1024 * rig.fapu["MNS"], (jaw, up, lo)
    p = rig.feature_point_positions(rig.deform(artic_faps(jaw=0.5, lip_open=0.5)))
    assert p["2.2"][1] - p["2.3"][1] > 0.3 * 1024 * rig.fapu["MNS"]


def test_cache_only_when_asked(tmp_path, rig):
    r1 = Rig(cache_dir=tmp_path)
    files = list(tmp_path.iterdir())
    assert len(files) == 1 and rig.face.content_hash()[:32] in files[0].name
    r2 = Rig(cache_dir=tmp_path)
    f = np.zeros(68)
    f[[2, 52, 18]] = [500, 200, 300]
    for k, v in r1.deform(f).items():
        assert np.array_equal(v, r2.deform(f)[k])
        assert np.array_equal(v, rig.deform(f)[k])


def test_normals_are_unit_and_outward(rig):
    V = rig.face.meshes["skin"][0]
    n = rig.normals("skin", V)
    assert np.allclose(np.linalg.norm(n, axis=1), 1, atol=1e-5)
    front = (V[:, 2] > 0.08) & (np.abs(V[:, 0]) < 0.01) & (V[:, 1] > 0.04)  # forehead
    assert (n[front, 2] > 0.5).all()


def test_normals_equal_the_naive_scatter_sum(rig):
    """The sparse fast path = area-weighted normals by np.add.at in float64, on a posed,
    randomly perturbed copy of every mesh (float32 result, C-contiguous)."""
    rng = np.random.default_rng(7)
    f = np.zeros(68)
    f[[2, 4, 52]] = [500, 300, 200]
    for name, V in rig.deform(f).items():
        F = np.asarray(rig.face.meshes[name][1])
        V = (V + rng.normal(scale=3e-4, size=V.shape)).astype(np.float32)
        n = rig.normals(name, V)
        assert n.dtype == np.float32 and n.shape == V.shape and n.flags.c_contiguous
        Vd = V.astype(float)
        fn = np.cross(Vd[F[:, 1]] - Vd[F[:, 0]], Vd[F[:, 2]] - Vd[F[:, 0]])
        want = np.zeros_like(Vd)
        for k in range(3):
            np.add.at(want, F[:, k], fn)
        want /= np.linalg.norm(want, axis=1, keepdims=True)
        assert np.abs(n - want).max() < 1e-4, name


def test_bad_fap_vector_shape(rig):
    with pytest.raises(ValueError, match="shape"):
        rig.deform(np.zeros(10))


def test_dict_input_equals_vector(rig):
    f = np.zeros(68)
    f[2] = 300
    a = rig.deform({3: 300})
    b = rig.deform(f)
    assert all(np.array_equal(a[k], b[k]) for k in a)


def test_unknown_scheme():
    from fapstream.errors import ConfigError
    with pytest.raises(ConfigError, match="unknown deformation scheme 'fancy'"):
        Rig(load_face(), scheme="fancy")


@pytest.mark.parametrize("face", [None, "ict"])
def test_inner_lip_samples_imprint_their_own_lip(face):
    """On a closed mouth the inner-lip curve's upper and lower halves coincide; each half's
    samples must imprint vertices of their own lip. Near the corners the default head's
    upper-half samples imprinted lower-lip vertices (17-20 mm from the middle): the jaw
    dragged them with no compensation, so the lips gaped there at p (issue 16). Which lip a
    vertex is, is the jaw's say: the lower lip's vertices move with it more."""
    from fapstream.renderers.spline_rig.splines import sample_parameters
    r = Rig(load_face(face))
    curve = next(c for c in r.face.curves if c.name == "inner_lip")
    assert list(curve.points) == ["2.5", "2.7", "2.2", "2.6", "2.4", "2.8", "2.3", "2.9"]
    imp = r.binding.imprint["inner_lip"]
    S = r.binding.samples[r.binding.curve_slices["inner_lip"]]
    P = np.array([r.face.feature_points[p] for p in curve.points])
    _, seg = sample_parameters(P, True, curve.samples)
    half_mw = 0.5 * abs(r.face.feature_points["2.4"][0] - r.face.feature_points["2.5"][0])
    jw = r.binding.jaw_weight
    up = np.flatnonzero((seg < 4) & (np.abs(S[:, 0]) < 0.9 * half_mw))
    lo = np.flatnonzero(seg >= 4)
    partner = lo[np.argmin(np.abs(S[up, 0][:, None] - S[lo, 0][None, :]), axis=1)]
    bad = jw[imp[up]] > jw[imp[partner]]
    assert not bad.any(), np.round(1000 * S[up[bad], 0], 1)
