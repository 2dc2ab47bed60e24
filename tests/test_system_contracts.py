"""The contract battery over every LeafSystem of the package (dm_control's
``domains_test`` is the model): whatever a system computes, a user composing it relies on

- a cloned Context continuing exactly as the original (all state is in the Context),
- outputs that do not alias state (changing what Eval returned changes nothing),
- nothing happening when no input changed (no hidden drift at rest),
- declared prerequisites being enough: after one input (or the state) changes, every
  output is what a fresh Context with that value gives (no stale cache).

Each case builds one system with two values for each of its inputs; a new LeafSystem
gets a case here (the last test fails until it has one).
"""

from __future__ import annotations

import copy
import dataclasses
import functools
import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import LeafSystem, PortDataType

import haptic_drake
from haptic_drake.config import per_object_approaches
from haptic_drake.config import GraspConfig
from haptic_drake.contact_types import FingerContacts, HandReading
from tests.support.tiny_db import action_twins_database, two_object_ring

BRICK = "061_foam_brick"


def _contacts(offset: float) -> FingerContacts:
    return FingerContacts(position=np.arange(9.0).reshape(3, 3) * 0.01 + offset,
                          normal=np.eye(3), force=np.ones(3), valid=np.ones(3, dtype=bool))


@dataclass
class Case:
    make: Callable[[], LeafSystem]
    inputs: dict[str, tuple[Any, Any]] = field(default_factory=dict)
    """Per input port: the value the battery runs with and a changed one."""
    at_rest: bool = False
    """With the first values fixed, nothing changes over time (no state drifts)."""
    run_for: float = 2.0


@functools.cache
def grasped_station() -> tuple[Any, Any]:
    """A GraspStation run to its first read, for the plant-fed systems' inputs: (station,
    its context)."""
    from haptic_drake.sim.station import GraspStation

    station = GraspStation(BRICK)
    simulator = Simulator(station)
    context = simulator.get_mutable_context()
    station.GetInputPort("wrist.yaw_command").FixValue(context, [0.4])
    t = station.cycler.timing
    simulator.AdvanceTo(t.first_latch + t.read - 1.0 / 64)
    return station, context


def _plant_inputs() -> tuple[Any, Any, Any, Any]:
    station, context = grasped_station()
    plant = station.scene.plant
    plant_context = plant.GetMyContextFromRoot(context)
    results = plant.get_contact_results_output_port().Eval(plant_context)
    poses = list(plant.get_body_poses_output_port().Eval(plant_context))
    moved = list(poses)
    index = int(station.scene.object_body.index())
    from pydrake.math import RigidTransform, RollPitchYaw

    moved[index] = RigidTransform(RollPitchYaw(0.0, 0.0, 0.3), [0.01, 0.0, 0.02]) @ poses[index]
    return station, results, poses, moved


def _driver() -> Case:
    from haptic_drake.sim.hand import BarrettHandDriver

    station = grasped_station()[0]
    scene = station.scene
    n = scene.plant.num_positions(scene.hand) + scene.plant.num_velocities(scene.hand)
    make = functools.partial(BarrettHandDriver, scene.plant, scene.hand, GraspConfig().scene.hand)
    return Case(make, {"grip": (np.zeros(4), np.array([1.0, 1.0, 1.0, 0.2])),
                       "hand_state": (np.zeros(n), np.full(n, 0.1))}, at_rest=True)


def _extractor() -> Case:
    from pydrake.multibody.plant import ContactResults

    from haptic_drake.sim.contacts import ContactExtractor

    station, results, poses, moved = _plant_inputs()
    scene = station.scene
    make = functools.partial(ContactExtractor, scene.plant, scene.hand, scene.object_body)
    return Case(make, {"contact_results": (results, ContactResults()),
                       "body_poses": (poses, moved)}, at_rest=True)


def _hand_state() -> Case:
    from pydrake.multibody.plant import ContactResults

    from haptic_drake.sim.hand_state import HandStateExtractor

    station, results, _, _ = _plant_inputs()
    scene, context = station.scene, grasped_station()[1]
    plant_context = scene.plant.GetMyContextFromRoot(context)
    hand = np.array(scene.plant.get_state_output_port(scene.hand).Eval(plant_context))
    wrist = np.array(scene.plant.get_state_output_port(scene.wrist).Eval(plant_context))
    make = functools.partial(HandStateExtractor, scene.plant, scene.hand, scene.wrist,
                             scene.approach_joint, scene.object_body)
    return Case(make, {"hand_state": (hand, hand + 0.1), "wrist_state": (wrist, wrist + 0.01),
                       "contact_results": (results, ContactResults())}, at_rest=True)


def _reading(height: float) -> HandReading:
    return HandReading(height, np.arange(6.0).reshape(3, 2) * 0.1 + height, height > 0.1)


def _yaw_sensor() -> Case:
    from haptic_drake.sim.pose_sensor import ObjectYawSensor

    station, _, poses, moved = _plant_inputs()
    return Case(functools.partial(ObjectYawSensor, station.scene.object_body),
                {"body_poses": (poses, moved)}, at_rest=True)


def _height_sensor() -> Case:
    from haptic_drake.sim.pose_sensor import ObjectHeightSensor

    station, _, poses, moved = _plant_inputs()
    return Case(functools.partial(ObjectHeightSensor, station.scene.object_body),
                {"body_poses": (poses, moved)}, at_rest=True)


def _geometry_sensor(sensor: type) -> Case:
    """A sensor built from the plant, its scene graph and the object (top, centre)."""
    station, _, poses, moved = _plant_inputs()
    scene = station.scene
    return Case(functools.partial(sensor, scene.plant, scene.scene_graph, scene.object_body),
                {"body_poses": (poses, moved)}, at_rest=True)


def _top_sensor() -> Case:
    from haptic_drake.sim.pose_sensor import ObjectTopSensor

    return _geometry_sensor(ObjectTopSensor)


def _centre_sensor() -> Case:
    from haptic_drake.sim.pose_sensor import ObjectCentreSensor

    return _geometry_sensor(ObjectCentreSensor)


def _measured_plan():
    from haptic_drake.sim.grasp import ActionPlan

    config = GraspConfig()
    policy = config.scene.policy
    return config, ActionPlan(policy.approach(config.scene.actions[0]), policy,
                              config.scene.actions)


def _sequencer() -> Case:
    from haptic_drake.sim.grasp import GraspSequencer

    config, plan = _measured_plan()  # the measured policy: the probe watches the wrench
    make = functools.partial(GraspSequencer, config.cycle, plan.approaches[0], plan,
                             config.probe, config.weigh, config.squeeze)
    return Case(make, {"wrist_wrench": (np.zeros(6), np.r_[np.zeros(5), 3.0]),
                       "hand_reading": (_reading(0.1), _reading(0.12))})


def _cycler() -> Case:
    from haptic_drake.sim.cycle import GraspCycler, LoopCycleConfig

    config, plan = _measured_plan()  # with the probe, the follow by touch
    make = functools.partial(GraspCycler, config.cycle, LoopCycleConfig(place=True, follow=True),
                             plan.approaches[0], 0.0, 1.0 / 512.0, plan, -0.12, None,
                             config.probe, True, config.weigh, config.squeeze, np.eye(3),
                             np.full(3, 5.0))
    return Case(make, {"grasp_yaw": ([0.3], [1.2]), "contacts": (_contacts(0.0), _contacts(0.1)),
                       "grasp_action": ([0.0], [1.0]),
                       "hand_reading": (_reading(0.1), _reading(0.12)),
                       "approach_force": ([-0.3], [-0.05]),
                       "wrist_wrench": (np.zeros(6), np.r_[np.zeros(5), 3.0]),
                       "breakaway": (np.ones(3), np.zeros(3)),
                       "distal_target": (np.full(3, 0.8), np.full(3, 0.7)),
                       "object_centre": ([0.01, -0.02], [0.03, 0.0])}, run_for=3.0)


def _wrist_sensor() -> Case:
    from haptic_drake.sim.wrist_ft import WristForceTorqueSensor

    station, context = grasped_station()
    plant = station.scene.plant
    forces = list(plant.get_reaction_forces_output_port().Eval(plant.GetMyContextFromRoot(context)))
    from pydrake.multibody.math import SpatialForce

    changed = [SpatialForce(f.rotational() + 0.1, f.translational() - 1.0) for f in forces]
    return Case(functools.partial(WristForceTorqueSensor, plant, station.scene.palm),
                {"reaction_forces": (forces, changed)}, at_rest=True)


def _contact_centre() -> Case:
    from pydrake.math import RigidTransform

    from haptic_drake.sim.touch_centre import ContactCentre

    station, _, poses, _ = _plant_inputs()
    palm = station.scene.palm
    moved = list(poses)
    moved[int(palm.index())] = RigidTransform([0.02, -0.01, 0.0]) @ poses[int(palm.index())]
    return Case(functools.partial(ContactCentre, palm),
                {"contacts": (_contacts(0.0), _contacts(0.1)), "body_poses": (poses, moved)},
                at_rest=True)


def _placer() -> Case:
    from pydrake.multibody.math import SpatialVelocity

    from haptic_drake.sim.placer import ObjectPlacer

    station, _, poses, moved = _plant_inputs()
    still = [SpatialVelocity.Zero()] * len(poses)
    moving = [SpatialVelocity([0.0, 0.0, 0.5], [0.01, 0.0, -0.02])] * len(poses)
    return Case(functools.partial(ObjectPlacer, station.scene.plant, station.scene.object_body,
                                  "shuffle", 1.0, 0.25, 0.1),
                {"body_poses": (poses, moved), "body_spatial_velocities": (still, moving)},
                run_for=2.125)  # into the second put-back


def _replay_source() -> Case:
    from haptic_drake.data.replay import RecordedGraspSource

    db = action_twins_database()  # 3 actions, every hand-state field
    return Case(functools.partial(RecordedGraspSource, db, 1.0, 0.25),
                {"grasp_yaw": ([0.3], [2.0]), "grasp_action": ([0.0], [2.0])})


def _measured_source() -> Case:
    from haptic_drake.data.measured import MeasuredContactSource, MeasuredGrasp

    grasps = [MeasuredGrasp(f"line {k}", _contacts(0.01 * k)) for k in range(3)]
    return Case(functools.partial(MeasuredContactSource, grasps, 1.0, 0.25))


def _reply_source() -> Case:
    from pydrake.common.value import AbstractValue

    from haptic_drake.diagrams.live import GraspReply, ReplyGraspSource

    replies = (AbstractValue.Make(GraspReply(_contacts(0.0), _reading(0.1))),
               AbstractValue.Make(GraspReply(_contacts(0.02), _reading(0.12))))
    return Case(ReplyGraspSource, {"grasp_yaw": ([0.3], [1.2]), "grasp_action": ([0.0], [1.0]),
                                   "reply": replies})


@functools.cache
def _recognizer():
    from haptic_drake.recognition import Recognizer

    return Recognizer.train(two_object_ring(), seed=0)


def _classifier() -> Case:
    from haptic_drake.recognition import PPFClassifier

    db = two_object_ring()
    one = FingerContacts(db.position[3].copy(), db.normal[3].copy(), db.force[3].copy(),
                         db.valid[3].copy())
    other = FingerContacts(db.position[40].copy(), db.normal[40].copy(), db.force[40].copy(),
                           db.valid[40].copy())
    hands = (HandReading(), HandReading(0.12, np.full((3, 2), 0.5), True))
    return Case(functools.partial(PPFClassifier, _recognizer(), 0.99, 1.0, 0.5),
                {"contacts": (one, other), "grasp_count": ([0.0], [1.0]),
                 "hand_reading": hands, "grasp_action": ([0.0], [1.0])}, at_rest=True)


def _controller() -> Case:
    from haptic_drake.exploration import ExplorationController

    yaws = np.radians(np.arange(0.0, 360.0, 10.0))
    return Case(functools.partial(ExplorationController, "passive", 2, yaws, None, 1.0, 0.0),
                {"belief": ([0.5, 0.5], [0.9, 0.1]), "object_yaw": ([0.0], [0.7])})


def _pose_classifier() -> Case:
    from haptic_drake.recognition.pose_classifier import PoseBeliefClassifier, train_pose_table

    db = two_object_ring()
    one = FingerContacts(db.position[3].copy(), db.normal[3].copy(), db.force[3].copy(),
                         db.valid[3].copy())
    other = FingerContacts(db.position[40].copy(), db.normal[40].copy(), db.force[40].copy(),
                           db.valid[40].copy())
    table = train_pose_table(_recognizer(), [db])
    return Case(functools.partial(PoseBeliefClassifier, _recognizer(), table, None, 1.0, 0.5),
                {"contacts": (one, other), "grasp_count": ([0.0], [1.0]),
                 "hand_yaw": ([0.2], [1.5]), "object_belief": ([0.5, 0.5], [0.1, 0.9])},
                at_rest=True)


def _settle_detector() -> Case:
    from haptic_drake.config import SettleConfig
    from haptic_drake.sim.settle import SettleDetector

    nq = nv = 8
    at_rest, closing = np.zeros(nq + nv), np.r_[np.zeros(nq), np.full(nv, 2.0)]
    return Case(functools.partial(SettleDetector, SettleConfig(), nq, nv, 1.0 / 512.0),
                {"hand_state": (at_rest, closing), "contacts": (_contacts(0.0), _contacts(0.01))})


CASES: dict[str, Callable[[], Case]] = {
    "BarrettHandDriver": _driver, "ContactExtractor": _extractor,
    "HandStateExtractor": _hand_state,
    "ObjectYawSensor": _yaw_sensor, "ObjectHeightSensor": _height_sensor,
    "ObjectTopSensor": _top_sensor, "ObjectCentreSensor": _centre_sensor,
    "GraspSequencer": _sequencer, "GraspCycler": _cycler,
    "RecordedGraspSource": _replay_source, "MeasuredContactSource": _measured_source,
    "ReplyGraspSource": _reply_source,
    "PPFClassifier": _classifier, "ExplorationController": _controller,
    "SettleDetector": _settle_detector, "PoseBeliefClassifier": _pose_classifier,
    "WristForceTorqueSensor": _wrist_sensor, "ContactCentre": _contact_centre,
    "ObjectPlacer": _placer,
}


# --- comparing what systems hold and give ---------------------------------------------

def _plain(value: Any) -> Any:
    """A comparable copy: arrays as float arrays, dataclasses as dicts, Drake values by
    their contents where the battery needs them."""
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {k: _plain(v) for k, v in vars(value).items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, np.ndarray):
        return np.array(value, dtype=float)
    if isinstance(value, (int, float, np.floating, np.integer, bool, np.bool_)):
        return float(value)
    if hasattr(value, "num_hydroelastic_contacts"):  # ContactResults: its sizes
        return [value.num_hydroelastic_contacts(), value.num_point_pair_contacts()]
    if hasattr(value, "F_Bq_W"):  # ExternallyAppliedSpatialForce: what it pushes, where
        return [float(value.body_index), np.array(value.p_BoBq_B),
                np.array(value.F_Bq_W.get_coeffs())]
    if hasattr(value, "GetAsMatrix4"):
        return np.array(value.GetAsMatrix4())
    return copy.deepcopy(value)


def _same(a: Any, b: Any) -> bool:
    if isinstance(a, dict):
        return a.keys() == b.keys() and all(_same(a[k], b[k]) for k in a)
    if isinstance(a, list):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b))
    if isinstance(a, np.ndarray):
        return a.shape == np.shape(b) and bool(np.array_equal(a, b, equal_nan=True))
    if isinstance(a, float):
        return a == b or (math.isnan(a) and math.isnan(b))
    return a == b


def _outputs(system: LeafSystem, context: Any) -> dict[str, Any]:
    return {system.get_output_port(i).get_name(): _plain(system.get_output_port(i).Eval(context))
            for i in range(system.num_output_ports())}


def _state(context: Any) -> dict[str, Any]:
    state = {f"x{i}": np.array(context.get_discrete_state(i).get_value())
             for i in range(context.num_discrete_state_groups())}
    state.update({f"a{i}": _plain(context.get_abstract_state(i).get_value())
                  for i in range(context.num_abstract_states())})
    state["xc"] = np.array(context.get_continuous_state_vector().CopyToVector())
    return state


def _fixed(case: Case, system: LeafSystem, which: int = 0, overrides: dict | None = None) -> Any:
    context = system.CreateDefaultContext()
    for name, values in case.inputs.items():
        value = (overrides or {}).get(name, values[which])
        system.GetInputPort(name).FixValue(context, value)
    return context


def _advance(system: LeafSystem, context: Any, to: float) -> Any:
    simulator = Simulator(system, context)
    simulator.AdvanceTo(to)
    return simulator.get_context()


@pytest.fixture(params=sorted(CASES))
def case(request) -> tuple[Case, LeafSystem]:
    built = CASES[request.param]()
    return built, built.make()


# --- the battery ----------------------------------------------------------------------

def test_a_cloned_context_continues_identically(case):
    spec, system = case
    context = _fixed(spec, system)
    _advance(system, context, spec.run_for / 2)
    clone = context.Clone()
    other = spec.make()  # and a second instance of the system from a copy of the Context
    _advance(system, context, spec.run_for)
    _advance(system, clone, spec.run_for)
    assert _same(_state(context), _state(clone))
    assert _same(_outputs(system, context), _outputs(system, clone))
    copied = other.CreateDefaultContext()
    copied.SetTimeStateAndParametersFrom(clone)
    for name, values in spec.inputs.items():
        other.GetInputPort(name).FixValue(copied, values[0])
    assert _same(_outputs(other, copied), _outputs(system, clone))


def _arrays(value: Any) -> list[np.ndarray]:
    """The float arrays a Python output value holds (itself, or a dataclass's fields)."""
    if isinstance(value, np.ndarray):
        return [value]
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return [v for v in vars(value).values() if isinstance(v, np.ndarray)]
    return []


ALIASING_CASES = ("ContactExtractor", "GraspCycler", "HandStateExtractor",
                  "MeasuredContactSource", "RecordedGraspSource", "ReplyGraspSource")
"""The systems with a Python (abstract) output that holds float arrays."""


def _writable_arrays(system: LeafSystem, context: Any) -> list[np.ndarray]:
    """The float arrays of the system's abstract outputs, as the cache holds them."""
    found = []
    for i in range(system.num_output_ports()):
        port = system.get_output_port(i)
        if port.get_data_type() == PortDataType.kAbstractValued:
            found += [a for a in _arrays(port.EvalAbstract(context).get_value())
                      if a.flags.writeable and a.dtype.kind == "f"]
    return found


def test_the_aliasing_cases_are_the_systems_with_python_outputs(case):
    spec, system = case
    context = _fixed(spec, system)
    has = bool(_writable_arrays(system, context))
    assert has == (type(system).__name__ in ALIASING_CASES)


@pytest.mark.parametrize("name", ALIASING_CASES)
def test_outputs_do_not_alias_state(name):
    """A Python output value is stored in the cache by reference (``set_value`` keeps the
    object), so one built on the state's own arrays (or the system's data, a database)
    hands the user them: writing into it would change what the system computes next.
    Vector outputs are copied into Drake's cache (``Eval`` returns a further copy) and
    cannot alias, so the abstract ports are the ones checked."""
    spec = CASES[name]()
    system = spec.make()
    context = _fixed(spec, system)
    _advance(system, context, spec.run_for / 2)
    before, outputs = _state(context), _outputs(system, context)
    arrays = _writable_arrays(system, context)
    for array in arrays:
        array[...] = np.nan
    assert arrays and _same(_state(context), before)
    fresh = _fixed(spec, system)
    fresh.SetTimeStateAndParametersFrom(context)
    assert _same(_outputs(system, fresh), outputs)


def test_nothing_happens_when_no_input_changed(case):
    spec, system = case
    context = _fixed(spec, system)
    first = _outputs(system, context)
    assert _same(_outputs(system, context), first)  # evaluating twice: the same
    if spec.at_rest:
        settled = _advance(system, context, spec.run_for)
        again = _state(settled)
        _advance(system, settled, 2 * spec.run_for)
        assert _same(_state(settled), again)


def test_declared_prerequisites_are_enough(case):
    spec, system = case
    context = _fixed(spec, system)
    _advance(system, context, spec.run_for / 2)
    for name, (_, changed) in spec.inputs.items():
        _outputs(system, context)  # fill every cache entry
        system.GetInputPort(name).FixValue(context, changed)
        fresh = _fixed(spec, system, overrides={name: changed})  # nothing cached (a Clone
        fresh.SetTimeStateAndParametersFrom(context)  # would copy the cache as well)
        assert _same(_outputs(system, context), _outputs(system, fresh)), name
        system.GetInputPort(name).FixValue(context, spec.inputs[name][0])
    for i in range(context.num_discrete_state_groups()):  # the state changes too
        _outputs(system, context)
        values = np.array(context.get_discrete_state(i).get_value())
        context.SetDiscreteState(i, values + 0.25)
        fresh = _fixed(spec, system)
        fresh.SetTimeStateAndParametersFrom(context)
        assert _same(_outputs(system, context), _outputs(system, fresh)), f"state {i}"


def test_every_leaf_system_of_the_package_has_a_case():
    import importlib
    import pkgutil

    found = set()
    for info in pkgutil.walk_packages(haptic_drake.__path__, "haptic_drake."):
        if info.name.startswith(("haptic_drake.cli", "haptic_drake_")) or "__main__" in info.name:
            continue
        module = importlib.import_module(info.name)
        for value in vars(module).values():
            if (isinstance(value, type) and issubclass(value, LeafSystem)
                    and value.__module__ == module.__name__ and not value.__name__.startswith("_")):
                found.add(value.__name__)
    assert found == set(CASES)
