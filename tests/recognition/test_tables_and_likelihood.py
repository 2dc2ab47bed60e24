"""Key tables against a plain-dict oracle, likelihoods, and the Bayes update by hand."""

from __future__ import annotations

from collections import Counter

import numpy as np
import pytest

from haptic_drake.recognition.config import FeatureConfig, LikelihoodConfig, NoiseConfig
from haptic_drake.recognition.features import grasp_keys, sample_noisy_contacts
from haptic_drake.recognition.likelihood import (
    bayes_update,
    grasp_likelihood,
    vote_ratio,
)
from haptic_drake.recognition.tables import (
    KeyTable,
    KeyTableError,
    build_table,
    load_table,
    object_rng,
    save_table,
    table_metadata,
)
from tests.support.tiny_db import ring_database

NOISE = NoiseConfig(position_mm=3.0, normal_deg=8.0, samples=20)


def random_database(seed: int = 0):
    rng = np.random.default_rng(seed)
    db = ring_database({"a": lambda y: (0.03, 0.06), "b": lambda y: (0.04, 0.05),
                        "c": lambda y: (0.02, 0.07)}, num_yaws=12)
    db.position = db.position + rng.normal(0, 0.004, db.position.shape)
    db.valid = rng.random(db.valid.shape) > 0.1
    return db


def oracle_counts(db, features, noise, seed):
    """The same samples counted into one dict per object, one key at a time."""
    tables = {}
    for k, name in enumerate(db.objects):
        rows = db.object_index == k
        p, n = sample_noisy_contacts(db.position[rows], db.normal[rows], noise,
                                     object_rng(seed, name))
        valid = np.broadcast_to(db.valid[rows][:, None, :], p.shape[:-1])
        keys, usable = grasp_keys(p, n, valid, features)
        counter = Counter()
        for key, ok in zip(keys.ravel().tolist(), usable.ravel().tolist()):
            if ok:
                counter[key] += 1
        tables[name] = counter
    return tables


@pytest.mark.parametrize("method", ["PN", "P", "triangle"])
def test_table_counts_and_votes_equal_a_dict_oracle(method):
    db = random_database()
    features = FeatureConfig(method=method, distance_step_mm=3.0, angle_step_deg=15.0)
    table = build_table(db, features, NOISE, seed=5)
    oracle = oracle_counts(db, features, NOISE, seed=5)
    assert set(table.keys.tolist()) == set().union(*oracle.values())
    for o, name in enumerate(db.objects):
        got = {int(k): int(c) for k, c in zip(table.keys, table.counts[:, o]) if c}
        assert got == dict(oracle[name])
    probe = np.concatenate([table.keys[::3], [12345, -7]])  # some known, two unknown keys
    expected = [sum(oracle[name].get(int(k), 0) for k in probe) for name in db.objects]
    np.testing.assert_array_equal(table.votes(probe), expected)


def test_an_object_added_to_the_table_leaves_the_others_counts_alone():
    db = random_database()
    features = FeatureConfig()
    small = build_table(db, features, NOISE, 1, objects=("a", "b"))
    big = build_table(db, features, NOISE, 1)
    for o in range(2):
        np.testing.assert_array_equal(big.lookup(small.keys)[:, o], small.counts[:, o])


def test_table_round_trips_and_refuses_other_inputs(tmp_path):
    db = random_database()
    features = FeatureConfig()
    table = build_table(db, features, NOISE, 2)
    path = save_table(table, tmp_path / "t.npz")
    again = load_table(path, expect=table_metadata([db], db.objects, features, NOISE, 2))
    np.testing.assert_array_equal(again.keys, table.keys)
    np.testing.assert_array_equal(again.counts, table.counts)
    with pytest.raises(KeyTableError, match="other seed"):
        load_table(path, expect=table_metadata([db], db.objects, features, NOISE, 3))
    with pytest.raises(KeyTableError, match="other features"):
        load_table(path, expect={"features": "method: P\n"})
    with pytest.raises(KeyTableError, match="other objects"):
        load_table(path, expect={"objects": ["a", "b"]})
    (tmp_path / "junk.npz").write_bytes(b"not a zip")
    with pytest.raises(KeyTableError, match="junk.npz: not a readable key table"):
        load_table(tmp_path / "junk.npz")


def test_empty_or_malformed_tables_are_refused():
    with pytest.raises(KeyTableError, match="empty"):
        KeyTable(np.zeros(0, np.int64), np.zeros((0, 2), np.int64), ("a", "b"))
    with pytest.raises(KeyTableError, match="not sorted"):
        KeyTable(np.array([3, 1]), np.ones((2, 1), np.int64), ("a",))
    db = random_database()
    db.valid[:] = False
    with pytest.raises(KeyTableError, match="empty"):
        build_table(db, FeatureConfig(), NOISE, 0)
    with pytest.raises(KeyTableError, match="no grasps of zz"):
        build_table(random_database(), FeatureConfig(), NOISE, 0, objects=("a", "zz"))


def test_vote_ratio_is_the_papers_with_a_floor():
    np.testing.assert_allclose(vote_ratio(np.array([3, 1, 0]), 0.0), [0.75, 0.25, 0.0])
    p = vote_ratio(np.array([3, 1, 0]), 0.03)
    np.testing.assert_allclose(p, [0.97 * 0.75 + 0.01, 0.97 * 0.25 + 0.01, 0.01])
    assert vote_ratio(np.zeros(3), 0.03) is None


def test_naive_bayes_is_smoothed_and_tempered_by_hand():
    table = KeyTable(np.array([10, 20]), np.array([[3, 0], [1, 4]]), ("a", "b"))
    config = LikelihoodConfig(name="naive_bayes", smoothing=1.0, evidence_per_grasp=1.0)
    keys = np.array([10, 10, 99])  # 99 was never seen
    # P(k|a) = (c + 1) / (4 + 1 * 3); P(k|b) = (c + 1) / (4 + 3)
    la = (4 / 7) * (4 / 7) * (1 / 7)
    lb = (1 / 7) * (1 / 7) * (1 / 7)
    tempered = np.array([la, lb]) ** (1.0 / 3)  # 3 samples count as one grasp
    np.testing.assert_allclose(grasp_likelihood(table, keys, config, samples=3),
                               tempered / tempered.sum())
    votes = grasp_likelihood(table, keys, LikelihoodConfig(name="votes", floor=0.0), 3)
    np.testing.assert_allclose(votes, [1.0, 0.0])
    assert grasp_likelihood(table, np.array([], np.int64), config, 3) is None


def test_bayes_update_by_hand_and_never_nan():
    belief = np.array([0.5, 0.3, 0.2])
    np.testing.assert_allclose(bayes_update(belief, np.array([0.2, 0.6, 0.2])),
                               np.array([0.1, 0.18, 0.04]) / 0.32)
    np.testing.assert_array_equal(bayes_update(belief, None), belief)
    np.testing.assert_array_equal(bayes_update(belief, np.zeros(3)), belief)
    np.testing.assert_array_equal(bayes_update(belief, np.array([np.nan, 1, 1])), belief)
    rng = np.random.default_rng(0)
    b = np.full(4, 0.25)
    for _ in range(2000):
        b = bayes_update(b, vote_ratio(rng.integers(0, 3, 4), 0.01))
        assert np.isfinite(b).all() and b.sum() == pytest.approx(1.0) and (b > 0).all()


def test_an_object_trained_on_fewer_grasps_gets_the_same_votes_for_the_same_shape():
    """Training databases may differ in size (a user's 36-yaw ring beside a 360-yaw one):
    two objects of one shape, one trained at a tenth of the yaws, must get equal shares of
    the votes, not a tenth; with equal sets the votes stay the paper's, unscaled."""
    shape = {"big": lambda yaw: (0.06, 0.05)}
    many = ring_database(shape, num_yaws=360)
    few = ring_database({"small": shape["big"]}, num_yaws=36)
    features, noise = FeatureConfig(), NoiseConfig()
    table = build_table([many, few], features, noise, seed=0)
    grasps = dict(zip(table.objects, table.metadata["grasps"]))
    assert grasps == {"big": 360, "small": 36}
    keys = np.unique(table.keys)
    share = dict(zip(table.objects, vote_ratio(table.votes(keys), 0.0)))
    assert share["small"] == pytest.approx(0.5, abs=0.05)
    equal = build_table(many, features, noise, seed=0)
    assert equal.vote_weights is None
    np.testing.assert_array_equal(equal.votes(keys), equal.lookup(keys).sum(axis=0))
