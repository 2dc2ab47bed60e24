"""What both loops are trained with: the recognizer over the union of the training
databases and, from a ring among them, the trained yaws and the pose predictions."""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from haptic_drake.errors import ConfigError
from haptic_drake.exploration.predictions import predict_pose_likelihoods, ring_candidates
from haptic_drake.exploration.strategies import (
    GraspCandidates,
    PosePredictions,
    validate_strategy,
)
from haptic_drake.recognition.config import RecognitionConfig
from haptic_drake.recognition.recognizer import Recognizer

if TYPE_CHECKING:
    from haptic_drake.sim.loop_config import LoopCycleConfig


def pose_ring(train_dbs: Sequence[Any], objects: Sequence[str] | None = None) -> Any | None:
    """The first training database, in training order, that is a ring holding every one of
    ``objects`` (default: every object of the training set): the active strategies' pose
    table."""
    from haptic_drake.data.training import is_ring, training_objects, training_order

    objects = training_objects(train_dbs) if objects is None else objects
    for db in training_order(train_dbs):
        if is_ring(db) and all(o in db.objects for o in objects):
            return db
    return None



def ring_poses(db: Any, objects: Sequence[str]) -> np.ndarray | GraspCandidates:
    """What passive draws from on a ring: its yaws (rad) when it has one action, else
    its (yaw, action) candidates."""
    candidates, _ = ring_candidates(db, tuple(objects))
    return candidates if candidates.actions.any() else candidates.yaws


def train_recognition(
    train_dbs: Sequence[Any], config: RecognitionConfig, strategy: str = "passive", *,
    train_seed: int = 0,
) -> tuple[Recognizer, PosePredictions | None, np.ndarray | GraspCandidates | None]:
    """What both loops are trained with: the recognizer (a table over every object of
    ``train_dbs``, in :func:`~haptic_drake.data.training.training_order`, so that the
    order of the databases does not matter), and from the first ring holding every one
    of those objects the trained yaws and, for active and infogain, the pose predictions
    (passive takes its yaws from any ring; from a ring of several actions, its
    :class:`GraspCandidates`, yaw x action). The decision threshold plays no part in
    training: it is the classifier's (and checked where it is given)."""
    from haptic_drake.data.training import is_ring, training_order

    validate_strategy(strategy)
    recognizer = Recognizer.train(list(train_dbs), config, seed=train_seed)
    ring = pose_ring(train_dbs, recognizer.objects)
    predictions, yaws = None, None
    if ring is not None:
        yaws = ring_poses(ring, recognizer.objects)
        if strategy != "passive":
            predictions = predict_pose_likelihoods(recognizer, ring, seed=train_seed)
    elif strategy != "passive":
        raise ConfigError(f"exploration {strategy!r} needs a ring among the training databases "
                          "that holds every trained object")
    else:
        any_ring = next((db for db in training_order(train_dbs) if is_ring(db)), None)
        if any_ring is not None:
            yaws = ring_poses(any_ring, any_ring.objects)
    return recognizer, predictions, yaws


def miss_table(train_dbs: Sequence[Any], recognizer: Recognizer,
                loop: LoopCycleConfig | None) -> np.ndarray | None:
    """Which trained grasps missed their object (:func:`ring_misses`), for a loop that
    avoids misses and a training set with a ring of every object; else None."""
    from haptic_drake.exploration.predictions import ring_misses

    ring = pose_ring(train_dbs, recognizer.objects) if loop and loop.avoid_misses else None
    return None if ring is None else ring_misses(ring, tuple(recognizer.objects))
