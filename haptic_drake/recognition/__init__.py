"""Touch -> belief: point pair features, key tables, likelihoods and the PPFClassifier."""

from haptic_drake.recognition.classifier import GraspCountError, PPFClassifier
from haptic_drake.recognition.config import (
    FAMILIES,
    HAND_FAMILIES,
    LIKELIHOODS,
    METHODS,
    FeatureConfig,
    LikelihoodConfig,
    NoiseConfig,
    RecognitionConfig,
    method_families,
)
from haptic_drake.recognition.features import (
    grasp_keys,
    point_pair_feature,
    sample_noisy_contacts,
)
from haptic_drake.recognition.likelihood import bayes_update, grasp_likelihood
from haptic_drake.recognition.recognizer import ContactsError, Recognizer
from haptic_drake.recognition.tables import (
    KeyTable,
    KeyTableError,
    build_table,
    load_table,
    save_table,
)

__all__ = [
    "LIKELIHOODS", "METHODS", "ContactsError", "FeatureConfig", "KeyTable", "KeyTableError",
    "LikelihoodConfig", "NoiseConfig", "PPFClassifier", "RecognitionConfig", "Recognizer",
    "bayes_update", "build_table", "grasp_keys", "grasp_likelihood", "load_table",
    "point_pair_feature", "sample_noisy_contacts", "save_table",
    "GraspCountError", "FAMILIES", "HAND_FAMILIES", "method_families",
]
