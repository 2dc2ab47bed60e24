"""Which failures of a grasp are data (status ``sim_failure``) and which are bugs.

A grasp database records what the simulator did, failures included: when Drake's contact
solver cannot advance the plant, that grasp's row says ``sim_failure`` with the solver's
message, and the sweep goes on. Anything else that goes wrong in a grasp (a ``TypeError``
in a LeafSystem callback, a ``RuntimeError`` of a user's code, a NaN check of ours) is a
bug: recording it as a failed grasp would hide it in the data, so it stops the sweep with
its traceback (the rule of :mod:`haptic_drake.errors`).

pydrake raises every C++ exception as a plain ``RuntimeError``, so Drake's own failures
are told apart by their message: the phrases below are the discrete-update failures of
Drake 1.51.1's contact solvers (SAP, TAMSI, FEM; the plant here is always discrete, so
no integrator runs).
A custom grasp function reports a failed simulation by raising :class:`SimulationFailure`
(or by returning a ``sim_failure`` outcome).
"""

from __future__ import annotations

DRAKE_SOLVER_FAILURES: tuple[str, ...] = (
    "The SAP solver failed to converge",  # the default discrete solver (SAP)
    "SapSolver: Non-monotonic convergence detected",
    "MultibodyPlant's discrete update solver failed to converge",  # TAMSI
    "FemSolver::AdvanceOneTimeStep() failed to converge",  # deformable bodies
)
"""Message phrases of Drake's simulator failures (the solver could not take the step)."""


class SimulationFailure(RuntimeError):
    """The simulation of one grasp failed (the solver gave up): recorded as ``sim_failure``."""


def is_simulation_failure(error: BaseException) -> bool:
    """Whether ``error`` is the simulator failing (data), not a bug (stop with a traceback)."""
    if isinstance(error, SimulationFailure):
        return True
    if type(error) is not RuntimeError:  # pydrake's C++ errors are plain RuntimeErrors
        return False
    message = str(error)
    return any(phrase in message for phrase in DRAKE_SOLVER_FAILURES)
