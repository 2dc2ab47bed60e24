"""ExplorationController alone: ports, forced updates, object yaw, visits."""

from __future__ import annotations

import numpy as np
import pytest

from haptic_drake.errors import ConfigError, UsageError
from haptic_drake.exploration import ExplorationController
from tests.exploration.test_strategies import constructed


def update(controller, context):
    state = controller.AllocateDiscreteVariables()
    controller.CalcForcedDiscreteVariableUpdate(context, state)
    context.SetDiscreteState(state)


def test_ports_and_a_passive_update():
    controller = ExplorationController("passive", 2, yaws=np.radians([0.0, 90.0, 180.0]))
    assert [controller.get_input_port(i).get_name() for i in range(2)] == ["belief", "object_yaw"]
    assert [controller.get_output_port(i).get_name() for i in range(2)] == ["grasp_yaw", "pose_index"]
    context = controller.CreateDefaultContext()
    controller.GetInputPort("belief").FixValue(context, [0.5, 0.5])
    seen = set()
    for _ in range(30):
        update(controller, context)  # object_yaw unconnected: treated as 0
        k = int(controller.GetOutputPort("pose_index").Eval(context)[0])
        assert controller.GetOutputPort("grasp_yaw").Eval(context)[0] == pytest.approx(
            np.radians([0.0, 90.0, 180.0])[k])
        seen.add(k)
    assert seen == {0, 1, 2}


def test_active_turns_the_relative_pose_into_a_hand_yaw_with_the_object_yaw():
    predictions = constructed(L=8, separating=5)  # poses every 45 deg; 225 deg separates
    controller = ExplorationController("active", 2, predictions=predictions)
    context = controller.CreateDefaultContext()
    controller.set_seed(context, 2)
    controller.GetInputPort("belief").FixValue(context, [0.7, 0.3])
    controller.GetInputPort("object_yaw").FixValue(context, [np.radians(30.0)])
    update(controller, context)  # the first grasp is random
    first = int(controller.GetOutputPort("pose_index").Eval(context)[0])
    update(controller, context)
    k = int(controller.GetOutputPort("pose_index").Eval(context)[0])
    assert first != 5 and k == 5  # seed 2 starts elsewhere; then the separating pose
    yaw = controller.GetOutputPort("grasp_yaw").Eval(context)[0]
    assert np.degrees(yaw) == pytest.approx((45.0 * k + 30.0) % 360.0)


def test_active_without_predictions_is_refused():
    with pytest.raises(ConfigError, match="needs pose predictions"):
        ExplorationController("infogain", 2, yaws=np.zeros(3))


def test_the_seed_stays_an_exact_int_and_seeds_past_2_53_differ():
    controller = ExplorationController("passive", 2, yaws=np.radians(np.arange(360.0)))
    first = []
    for seed in (2**53, 2**53 + 1):  # one double: through a float they were one seed
        context = controller.CreateDefaultContext()
        controller.set_seed(context, seed)
        controller.GetInputPort("belief").FixValue(context, [0.5, 0.5])
        update(controller, context)
        first.append(int(controller.GetOutputPort("pose_index").Eval(context)[0]))
        assert first[-1] == np.random.default_rng([seed, 0, 3]).integers(360)
    assert first[0] != first[1]
    assert controller.seed(context) == 2**53 + 1
    with pytest.raises(UsageError, match="seed must be >= 0, got -1"):
        controller.set_seed(controller.CreateDefaultContext(), -1)
