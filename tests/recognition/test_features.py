"""Point pair features and keys: hand-worked values, rigid invariance, P ignores normals."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from haptic_drake.errors import ConfigError
from haptic_drake.recognition import point_pair_feature
from haptic_drake.recognition.config import FeatureConfig, NoiseConfig
from haptic_drake.recognition.features import (
    angle_between,
    grasp_keys,
    pair_features,
    sample_noisy_contacts,
)

# A grasp worked by hand: F1 and F2 on the -y side, F3 opposite, outward normals.
POSITION = np.array([[-0.01, -0.03, 0.1], [0.01, -0.03, 0.1], [0.0, 0.04, 0.1]])
NORMAL = np.array([[0.0, -1.0, 0.0], [0.0, -1.0, 0.0], [0.0, 1.0, 0.0]])


def test_point_pair_feature_hand_worked():
    # d = (0.02, 0, 0): |d| = 0.02, both normals perpendicular to d, parallel to each other.
    f = point_pair_feature(POSITION[0], NORMAL[0], POSITION[1], NORMAL[1])
    np.testing.assert_allclose(f, [0.02, math.pi / 2, math.pi / 2, 0.0], atol=1e-15)
    # F1 -> F3: d = (0.01, 0.07, 0); n1 = -y is 180 - atan(0.07/0.01)... worked below.
    d = np.array([0.01, 0.07, 0.0])
    a1 = math.acos(-0.07 / np.linalg.norm(d))
    a2 = math.acos(0.07 / np.linalg.norm(d))
    f = point_pair_feature(POSITION[0], NORMAL[0], POSITION[2], NORMAL[2])
    np.testing.assert_allclose(f, [np.linalg.norm(d), a1, a2, math.pi], atol=1e-12)


def test_angles_are_accurate_near_zero_and_pi():
    tiny = 1e-9
    a = np.array([1.0, 0.0, 0.0])
    b = np.array([math.cos(tiny), math.sin(tiny), 0.0])
    assert angle_between(a, b) == pytest.approx(tiny, rel=1e-6)  # arccos would give 0
    assert angle_between(a, -b) == pytest.approx(math.pi - tiny, abs=1e-15)


def test_feature_broadcasts_over_leading_dimensions():
    p = np.broadcast_to(POSITION, (4, 7, 3, 3))
    n = np.broadcast_to(NORMAL, (4, 7, 3, 3))
    f = pair_features(p, n)
    assert f.shape == (4, 7, 3, 4)
    np.testing.assert_allclose(f[2, 5], pair_features(POSITION, NORMAL))


unit = st.floats(-1.0, 1.0)


@settings(max_examples=60, deadline=None)
@given(rotation=st.lists(unit, min_size=4, max_size=4).filter(lambda q: np.linalg.norm(q) > 0.1),
       shift=st.lists(st.floats(-0.5, 0.5), min_size=3, max_size=3))
def test_feature_is_invariant_under_rigid_motions(rotation, shift):
    R = Rotation.from_quat(rotation).as_matrix()
    p, n = POSITION @ R.T + np.array(shift), NORMAL @ R.T
    np.testing.assert_allclose(pair_features(p, n), pair_features(POSITION, NORMAL), atol=1e-9)


def test_keys_are_invariant_under_a_rigid_motion_and_differ_between_grasps():
    R = Rotation.from_euler("xyz", [0.3, -1.1, 2.0]).as_matrix()
    config = FeatureConfig(method="PN")
    valid = np.ones(3, bool)
    k0, _ = grasp_keys(POSITION, NORMAL, valid, config)
    k1, _ = grasp_keys(POSITION @ R.T + 0.2, NORMAL @ R.T, valid, config)
    np.testing.assert_array_equal(k0, k1)
    wider = POSITION * np.array([1.0, 1.5, 1.0])
    k2, _ = grasp_keys(wider, NORMAL, valid, config)
    assert not np.array_equal(k0, k2)


def test_p_and_triangle_keys_ignore_normals_and_pn_does_not():
    valid = np.ones(3, bool)
    turned = NORMAL @ Rotation.from_euler("z", 0.7).as_matrix().T
    for method in ("P", "triangle"):
        config = FeatureConfig(method=method)
        np.testing.assert_array_equal(grasp_keys(POSITION, NORMAL, valid, config)[0],
                                      grasp_keys(POSITION, turned, valid, config)[0])
    config = FeatureConfig(method="PN")
    assert not np.array_equal(grasp_keys(POSITION, NORMAL, valid, config)[0],
                              grasp_keys(POSITION, turned, valid, config)[0])


def test_finger_labels_tell_pairs_apart_and_canonical_order_ignores_them():
    valid = np.ones(3, bool)
    # Swap F1 and F2: with labels the keys change place; F1-F3 and F2-F3 are mirror twins.
    swapped = POSITION[[1, 0, 2]], NORMAL[[1, 0, 2]]
    labelled = FeatureConfig(finger_labels=True)
    canonical = FeatureConfig(finger_labels=False)
    k, _ = grasp_keys(POSITION, NORMAL, valid, labelled)
    assert len(set(k.tolist())) == 3
    kc, _ = grasp_keys(POSITION, NORMAL, valid, canonical)
    ks, _ = grasp_keys(*swapped, valid, canonical)
    assert sorted(kc.tolist()) == sorted(ks.tolist())
    assert kc[1] == kc[2]  # F1-F3 and F2-F3 mirror each other: one key without labels


def test_invalid_fingers_give_keys_of_valid_pairs_only():
    position, normal = POSITION.copy(), NORMAL.copy()
    position[1], normal[1] = np.nan, np.nan
    valid = np.array([True, False, True])
    _, usable = grasp_keys(position, normal, valid, FeatureConfig(method="PN"))
    np.testing.assert_array_equal(usable, [False, True, False])
    _, usable = grasp_keys(position, normal, valid, FeatureConfig(method="triangle"))
    np.testing.assert_array_equal(usable, [False])
    _, usable = grasp_keys(position, normal, np.zeros(3, bool), FeatureConfig(method="P"))
    assert not usable.any()


def test_noise_has_the_configured_size_and_comes_from_the_generator():
    noise = NoiseConfig(position_mm=2.0, normal_deg=5.0, samples=4000)
    p, n = sample_noisy_contacts(POSITION, NORMAL, noise, np.random.default_rng(1))
    assert p.shape == n.shape == (4000, 3, 3)
    assert np.std(p - POSITION, axis=0).mean() == pytest.approx(2e-3, rel=0.05)
    np.testing.assert_allclose(np.linalg.norm(n, axis=-1), 1.0)
    tilt = np.degrees(angle_between(n, NORMAL))
    # Rayleigh with scale sigma: mean sigma * sqrt(pi / 2).
    assert tilt.mean() == pytest.approx(5.0 * math.sqrt(math.pi / 2), rel=0.05)
    again, _ = sample_noisy_contacts(POSITION, NORMAL, noise, np.random.default_rng(1))
    np.testing.assert_array_equal(p, again)


def test_noise_on_the_contacts_keeps_each_sample_a_grasp():
    """docs/recognition.md: the noise perturbs contacts, not features (the paper's
    way), so a sample's features come from one set of three noisy contacts: its pair
    distances close a triangle, and a distance varies by sqrt(2) x the position noise
    (both ends move)."""
    noise = NoiseConfig(position_mm=2.0, normal_deg=5.0, samples=20000)
    p, n = sample_noisy_contacts(POSITION, NORMAL, noise, np.random.default_rng(2))
    f = pair_features(p, n)  # pairs F1-F2, F1-F3, F2-F3
    d12, d13, d23 = f[..., 0, 0], f[..., 1, 0], f[..., 2, 0]
    assert np.all(d12 + d23 >= d13) and np.all(d12 + d13 >= d23) and np.all(d13 + d23 >= d12)
    assert np.std(d12) == pytest.approx(math.sqrt(2) * 2e-3, rel=0.05)


def test_bad_feature_config_is_named():
    with pytest.raises(ConfigError, match="unknown method 'PPN'.*PN, P, triangle"):
        FeatureConfig(method="PPN").validate()
    with pytest.raises(ConfigError, match="distance_step_mm"):
        FeatureConfig(distance_step_mm=0.0).validate()
