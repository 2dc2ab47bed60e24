"""Measured contacts from a real hand: a file of grasps fed to the same PPFClassifier.

A user with a real Barrett hand has contacts, not a simulator. This module reads them and
plays them, grasp after grasp, into a Drake diagram (:class:`MeasuredContactSource` ->
:class:`~haptic_drake.recognition.classifier.PPFClassifier`), so that ``identify
--contacts FILE`` gives the belief after each grasp and the decision.

Two formats, both in the palm frame P (metres; the normal is the object's outward
surface normal, a unit vector):

- CSV in the ``db export`` layout (``haptic_drake.data.database.CSV_COLUMNS``): one row
  per finger, grouped into grasps by ``pose_index`` (and ``object`` if given); required
  columns ``pose_index, finger, valid, px, py, pz, nx, ny, nz``; ``yaw_deg`` and
  ``force`` are read if present, every other column is ignored (a real hand's file has
  no ``object``). Every grasp needs a row for each of F1, F2 and F3 (``valid`` 0 for a
  finger that touched nothing: its cells may be empty).
- JSON lines (``-`` reads standard input): one grasp per line, ``{"yaw_deg": 30,
  "fingers": [{"name": "F1", "valid": true, "position": [x, y, z], "normal": [x, y, z],
  "force": 1.2}, ...]}``: the ``fingers`` of ``haptic-drake grasp --json``.

A malformed row, a missing finger or a normal that is not a unit vector is one
:class:`ContactsFileError` naming the file and the line.
"""

from __future__ import annotations

import csv
import io
import json
import math
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterable

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import Context, DiscreteValues, LeafSystem

from haptic_drake.contact_types import FINGER_NAMES, FingerContacts
from haptic_drake.errors import HapticDrakeError

REQUIRED_COLUMNS = ("pose_index", "finger", "valid", "px", "py", "pz", "nx", "ny", "nz")
UNIT_TOLERANCE = 1e-3
"""How far from 1 a normal's length may be (it is then normalised)."""


class ContactsFileError(HapticDrakeError, ValueError):
    """A measured-contacts file that cannot be read (names the file and line)."""


@dataclass(frozen=True)
class MeasuredGrasp:
    """One grasp of a real hand: its contacts (palm frame) and the hand yaw, if known."""

    label: str
    """Where it came from (``pose_index 3`` or ``line 4``), for messages."""
    contacts: FingerContacts
    yaw_deg: float = float("nan")


def _number(text: str, where: str, name: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise ContactsFileError(f"{where}: {name} is not a number: {text!r}") from None
    if not math.isfinite(value):
        raise ContactsFileError(f"{where}: {name} is not finite: {text!r}")
    return value


def _finger(valid: bool, position: list[float] | None, normal: list[float] | None,
            force: float, where: str) -> tuple[np.ndarray, np.ndarray, float]:
    if not valid:
        return np.full(3, np.nan), np.full(3, np.nan), float("nan")
    p, n = np.asarray(position, dtype=float), np.asarray(normal, dtype=float)
    length = float(np.linalg.norm(n))
    if abs(length - 1.0) > UNIT_TOLERANCE:
        raise ContactsFileError(f"{where}: the normal is not a unit vector (length {length:.4g})")
    return p, n / length, force


def _grasp(label: str, fingers: dict[str, tuple[np.ndarray, np.ndarray, float, bool]],
           yaw: float, where: str) -> MeasuredGrasp:
    missing = [f for f in FINGER_NAMES if f not in fingers]
    if missing:
        raise ContactsFileError(f"{where}: grasp {label} has no row for finger "
                                f"{', '.join(missing)} (give it with valid 0 if it touched nothing)")
    pos = np.array([fingers[f][0] for f in FINGER_NAMES])
    nor = np.array([fingers[f][1] for f in FINGER_NAMES])
    force = np.array([fingers[f][2] for f in FINGER_NAMES])
    valid = np.array([fingers[f][3] for f in FINGER_NAMES], dtype=bool)
    return MeasuredGrasp(label, FingerContacts(pos, nor, force, valid), yaw)


def read_contacts_csv(text: str, source: str) -> list[MeasuredGrasp]:
    """Grasps from CSV text in the ``db export`` layout (see the module docstring)."""
    reader = csv.reader(io.StringIO(text))
    try:
        header = [h.strip() for h in next(reader)]
    except StopIteration:
        raise ContactsFileError(f"{source}: empty file (no header)") from None
    missing = [c for c in REQUIRED_COLUMNS if c not in header]
    if missing:
        raise ContactsFileError(f"{source}: line 1: missing column(s) {', '.join(missing)} "
                                f"(the `db export` layout: {', '.join(REQUIRED_COLUMNS)}, ...)")
    col = {name: i for i, name in enumerate(header)}
    groups: dict[tuple[str, str], dict[str, Any]] = {}
    for line, row in enumerate(reader, start=2):
        if not any(cell.strip() for cell in row):
            continue
        where = f"{source}: line {line}"
        if len(row) != len(header):
            raise ContactsFileError(f"{where}: {len(row)} cells, the header has {len(header)}")
        cell = {name: row[i].strip() for name, i in col.items()}
        finger = cell["finger"]
        if finger not in FINGER_NAMES:
            raise ContactsFileError(f"{where}: finger must be one of {', '.join(FINGER_NAMES)}, got {finger!r}")
        if cell["valid"] not in ("0", "1"):
            raise ContactsFileError(f"{where}: valid must be 0 or 1, got {cell['valid']!r}")
        valid = cell["valid"] == "1"
        key = (cell.get("object", ""), cell["pose_index"])
        group = groups.setdefault(key, {"fingers": {}, "line": line, "yaw": float("nan")})
        if finger in group["fingers"]:
            raise ContactsFileError(f"{where}: a second row for {finger} of grasp {cell['pose_index']}")
        if cell.get("yaw_deg"):
            group["yaw"] = _number(cell["yaw_deg"], where, "yaw_deg")
        position = normal = None
        force = float("nan")
        if valid:
            position = [_number(cell[c], where, c) for c in ("px", "py", "pz")]
            normal = [_number(cell[c], where, c) for c in ("nx", "ny", "nz")]
            force = _number(cell["force"], where, "force") if cell.get("force") else float("nan")
        p, n, f = _finger(valid, position, normal, force, where)
        group["fingers"][finger] = (p, n, f, valid)
    grasps = [_grasp(f"pose_index {k[1]}", g["fingers"], g["yaw"], f"{source}: line {g['line']}")
              for k, g in groups.items()]
    if not grasps:
        raise ContactsFileError(f"{source}: no grasps in it")
    return grasps


def read_contacts_jsonl(lines: Iterable[str], source: str) -> list[MeasuredGrasp]:
    """Grasps from JSON lines (see the module docstring)."""
    grasps = []
    for line_no, line in enumerate(lines, start=1):
        if not line.strip():
            continue
        where = f"{source}: line {line_no}"
        try:
            record = json.loads(line)
            fingers_in = record["fingers"]
            fingers = {}
            for finger in fingers_in:
                name, valid = finger["name"], finger["valid"]
                if name not in FINGER_NAMES:
                    raise ContactsFileError(f"{where}: finger must be one of {', '.join(FINGER_NAMES)}, got {name!r}")
                if not isinstance(valid, bool):
                    raise ContactsFileError(f"{where}: {name}: valid must be true or false")
                position = finger.get("position") if valid else None
                normal = finger.get("normal") if valid else None
                if valid and not (isinstance(position, list) and len(position) == 3
                                  and isinstance(normal, list) and len(normal) == 3):
                    raise ContactsFileError(f"{where}: {name}: position and normal must be [x, y, z]")
                force = finger.get("force")
                p, n, f = _finger(valid, position, normal,
                                  float(force) if force is not None else float("nan"), where)
                fingers[name] = (p, n, f, valid)
            yaw = float(record.get("yaw_deg", float("nan")))
        except ContactsFileError:
            raise
        except (ValueError, KeyError, TypeError) as err:
            raise ContactsFileError(f"{where}: not a grasp record ({type(err).__name__}: {err})") from None
        grasps.append(_grasp(f"line {line_no}", fingers, yaw, where))
    if not grasps:
        raise ContactsFileError(f"{source}: no grasps in it")
    return grasps


def read_contacts(path: str | Path) -> list[MeasuredGrasp]:
    """Grasps from a CSV file (``.csv``), a JSON-lines file, or standard input (``-``)."""
    if str(path) == "-":
        return read_contacts_jsonl(sys.stdin, "standard input")
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ContactsFileError(f"contacts file {path}: no such file") from None
    except (OSError, UnicodeDecodeError) as err:
        raise ContactsFileError(f"contacts file {path}: cannot be read: {err}") from None
    if path.suffix.lower() == ".csv":
        return read_contacts_csv(text, str(path))
    return read_contacts_jsonl(text.splitlines(), str(path))


class MeasuredContactSource(LeafSystem):
    """Plays measured grasps, one per period, in the file's order.

    Output ports:
        contacts: :class:`FingerContacts` of the last grasp (palm frame), as the
            ContactExtractor gives them.
        grasp_count (1): grasps played so far (stops at the number of grasps).
    State (discrete): [grasp count].
    Events: periodic discrete update every ``period`` s at ``offset``: the next grasp.
    Parameters: the grasps (a real hand's: there is no yaw to command, so there is no
        input; the hand yaws recorded are reported, not used).
    """

    def __init__(self, grasps: list[MeasuredGrasp], period: float = 1.0, offset: float = 0.0):
        super().__init__()
        self._grasps = list(grasps)
        self._state = self.DeclareDiscreteState(np.zeros(1))
        deps = {self.discrete_state_ticket(self._state)}
        self.DeclareAbstractOutputPort(
            "contacts", lambda: AbstractValue.Make(FingerContacts()), self._calc_contacts,
            prerequisites_of_calc=deps)
        self.DeclareVectorOutputPort(
            "grasp_count", 1, lambda c, out: out.SetAtIndex(0, self.count(c)),
            prerequisites_of_calc=deps)
        self.DeclarePeriodicDiscreteUpdateEvent(period, offset, self._update)

    @property
    def grasps(self) -> list[MeasuredGrasp]:
        return list(self._grasps)

    def count(self, context: Context) -> int:
        return int(context.get_discrete_state(self._state).get_value()[0])

    def _update(self, context: Context, state: DiscreteValues) -> None:
        state.set_value(self._state, np.array([float(min(self.count(context) + 1, len(self._grasps)))]))

    def _calc_contacts(self, context: Context, output: AbstractValue) -> None:
        k = self.count(context)
        if k == 0:
            output.set_value(FingerContacts())
            return
        c = self._grasps[k - 1].contacts
        output.set_value(FingerContacts(c.position.copy(), c.normal.copy(), c.force.copy(),
                                        c.valid.copy()))


@dataclass
class MeasuredResult:
    """The belief after each measured grasp and the decision."""

    objects: tuple[str, ...]
    decision: int
    grasps: int
    beliefs: list[list[float]] = field(default_factory=list)
    labels: list[str] = field(default_factory=list)

    @property
    def decided_object(self) -> str | None:
        return self.objects[self.decision] if self.decision >= 0 else None


def identify_measured(recognizer: Any, grasps: list[MeasuredGrasp], threshold: float | None = None,
                      seed: int = 0) -> MeasuredResult:
    """Run measured grasps through MeasuredContactSource -> PPFClassifier in one diagram
    until a belief passes the threshold or the grasps run out."""
    from pydrake.systems.analysis import Simulator
    from pydrake.systems.framework import DiagramBuilder

    from haptic_drake.recognition.classifier import PPFClassifier

    period = 1.0
    builder = DiagramBuilder()
    source = builder.AddNamedSystem("measured_contacts", MeasuredContactSource(grasps, period, period / 4))
    classifier = builder.AddNamedSystem(
        "ppf_classifier", PPFClassifier(recognizer, threshold, poll_period=period, poll_offset=period / 2))
    builder.Connect(source.GetOutputPort("contacts"), classifier.GetInputPort("contacts"))
    builder.Connect(source.GetOutputPort("grasp_count"), classifier.GetInputPort("grasp_count"))
    diagram = builder.Build()
    simulator = Simulator(diagram)
    root = simulator.get_mutable_context()
    classifier.set_seed(classifier.GetMyMutableContextFromRoot(root), seed)
    result = MeasuredResult(objects=classifier.objects, decision=-1, grasps=0)
    for k in range(1, len(grasps) + 1):
        simulator.AdvanceTo(k * period)
        ctx = classifier.GetMyContextFromRoot(root)
        result.beliefs.append(classifier.belief(ctx).tolist())
        result.labels.append(grasps[k - 1].label)
        result.grasps = classifier.grasps_used(ctx)
        result.decision = classifier.decision(ctx)
        if result.decision != -1:  # an object, or "unknown" (-2, the reject option)
            break
    return result
