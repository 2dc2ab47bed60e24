"""GraspCycler's timing is checked against the plant's time step, not the default one."""

from __future__ import annotations

import pytest

from haptic_drake.config import per_object_approaches
from haptic_drake.config import GraspConfig
from haptic_drake.diagrams import build_physics_loop_diagram
from haptic_drake.errors import ConfigError
from haptic_drake.recognition import Recognizer
from haptic_drake.recognition.config import RecognitionConfig
from haptic_drake.sim.cycle import GraspCycler, LoopCycleConfig
from tests.support.tiny_db import ring_database

CONFIG = GraspConfig()
APPROACH = per_object_approaches()["061_foam_brick"]
FINE = 1.0 / 1024.0
LOOP = LoopCycleConfig(turn_time=97 * FINE)  # on the 1/1024 s grid, off the 1/512 s one


def test_a_loop_on_a_finer_plant_step_is_accepted_on_that_step():
    LOOP.validate(FINE)  # what the loop promises for a 1/1024 s plant
    cycler = GraspCycler(CONFIG.cycle, LOOP, APPROACH, lift=0.05, time_step=FINE)
    assert cycler.timing.loop.turn_time == 97 * FINE
    with pytest.raises(ConfigError, match=r"loop.turn_time .* plant time_step 0.001953125 s"):
        GraspCycler(CONFIG.cycle, LOOP, APPROACH, lift=0.05)  # the 1/512 s default


def test_the_physics_loop_on_a_1_1024_s_plant_takes_a_loop_config_valid_for_it():
    # The diagram checked the loop against the plant's step and the cycler then refused it
    # against the default one.
    db = ring_database({"061_foam_brick": lambda yaw: (0.03, 0.06),
                        "025_mug": lambda yaw: (0.03, 0.08)})
    recognizer = Recognizer.train(db, RecognitionConfig(), seed=0)
    config = GraspConfig()
    config.scene.plant.time_step = FINE
    parts = build_physics_loop_diagram(recognizer, "foam_brick", config=config, loop=LOOP)
    assert parts.scene.plant.time_step() == FINE
    assert parts.cycler.timing.loop.turn_time == 97 * FINE
