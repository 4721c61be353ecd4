"""The nonlinear-programming solvers that ship free with the ``drake`` wheel.

``snopt``, ``ipopt`` and ``nlopt`` (NLopt's SLSQP), chosen by name, or ``auto``
for the first available of those in that order. Iteration counts are read from
IPOPT's own log file; Drake's SNOPT and NLopt interfaces report none (Drake's SNOPT
build writes no iteration log), so for them ``iterations`` is ``None``. Every solve
also counts its function evaluations (each new point at which the solver evaluates
the program), whatever the solver.
"""

from __future__ import annotations

import logging
import re
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from pydrake.solvers import (
    IpoptSolver,
    MathematicalProgram,
    MathematicalProgramResult,
    NloptSolver,
    SnoptSolver,
    SolverOptions,
)

from .errors import SolverUnavailableError

SOLVERS = {"snopt": SnoptSolver, "ipopt": IpoptSolver, "nlopt": NloptSolver}
SOLVER_NAMES = ("auto", *SOLVERS)


def available_solvers() -> list[str]:
    """Names of the solvers this drake build has and may use (no licence needed)."""
    return [name for name, cls in SOLVERS.items() if cls().available() and cls().enabled()]


def resolve_solver(name: str) -> str:
    """Map ``auto`` or a name to an available solver name, or raise SolverUnavailableError."""
    key = str(name).lower()
    if key not in SOLVER_NAMES:
        raise SolverUnavailableError(
            f"unknown solver {name!r}; choose one of {', '.join(SOLVER_NAMES)}"
        )
    have = available_solvers()
    if key == "auto":
        if not have:
            raise SolverUnavailableError("no nonlinear solver (snopt, ipopt, nlopt) is available")
        return have[0]
    if key not in have:
        raise SolverUnavailableError(
            f"solver {key!r} is not available in this drake build; available: "
            f"{', '.join(have) or 'none'}"
        )
    return key


@dataclass(frozen=True)
class SolveOutcome:
    """What one call of a solver returned."""

    result: MathematicalProgramResult
    success: bool
    status: str
    iterations: int | None
    evaluations: int
    cost: float | None = None  # where it differs from the result's optimal cost

    @property
    def optimal_cost(self) -> float:
        return float(self.result.get_optimal_cost()) if self.cost is None else self.cost


# IPOPT from a point that is already optimal. Drake's IPOPT interface cannot pass the
# multipliers of a warm start and Drake runs IPOPT's adaptive barrier update; from the
# optimum that first moves away and then spends 50-600 quasi-Newton iterations coming
# back (measured on the swing-up's final stage). A small monotone barrier, a small push
# off the bounds and bound multipliers consistent with that barrier certify the point in
# 1-5 iterations instead (2 and 3 links, 41 knots).
IPOPT_WARM_START = {"mu_strategy": "monotone", "mu_init": 1e-6, "bound_push": 1e-8,
                    "bound_frac": 1e-8, "bound_mult_init_method": "mu-based"}


IPOPT_TOL = 1e-4
"""IPOPT's overall tolerance: its quasi-Newton (Drake gives it no Hessian) certifies optimality
slowly; this looser tolerance with a tight constraint tolerance keeps plans feasible."""


NLOPT_WARM_XTOL = 1e-6

NLOPT_WARM_CONSTRAINT_TOL = 1e-6
"""NLopt's constraint tolerance from a warm start (if looser than the one asked for). SLSQP
only stops on a small step if its iterate satisfies every constraint to this; from the 3-link
plan's meshed knots (feasible to 1e-8 already) its steps keep leaving 1e-8, and it ran into
its evaluation cap (100 evaluations, 190 s, cost unchanged to 1e-10); with 1e-6 it stops after
27 evaluations (48 s; each SLSQP iteration factors a dense 648-variable problem, about 1.2 s).
1e-6 still holds the goal to the 1e-6 the swing-up promises."""


def _options(name: str, log: Path, max_iterations: int, tolerance: float,
             warm_start: bool) -> SolverOptions:
    opts = SolverOptions()
    sid = SOLVERS[name]().solver_id()
    if name == "snopt":
        opts.SetOption(sid, "Major iterations limit", max_iterations)
        opts.SetOption(sid, "Major feasibility tolerance", tolerance)
        opts.SetOption(sid, "Major optimality tolerance", 1e-5)
    elif name == "ipopt":
        opts.SetOption(sid, "output_file", str(log))
        opts.SetOption(sid, "file_print_level", 3)
        opts.SetOption(sid, "print_level", 0)
        opts.SetOption(sid, "max_iter", max_iterations)
        opts.SetOption(sid, "tol", IPOPT_TOL)
        opts.SetOption(sid, "constr_viol_tol", tolerance)
        # Drake's IPOPT factors with SPRAL, whose default matching-based scaling redoes the
        # symbolic analysis at every factorization: a third of IPOPT's time on the swing-up's
        # small programs (3-link seeds: 2.0 -> 1.35 s for 12 starts, same iterates).
        opts.SetOption(sid, "spral_scaling", "none")
        if warm_start:
            for key, value in IPOPT_WARM_START.items():
                opts.SetOption(sid, key, value)
    elif name == "nlopt":
        opts.SetOption(sid, "max_eval", 50 * max_iterations)
        opts.SetOption(sid, "constraint_tol",
                       max(tolerance, NLOPT_WARM_CONSTRAINT_TOL) if warm_start else tolerance)
        # From an optimum, SLSQP creeps on for ~200 evaluations to a 1e-8 relative step
        # (14 s for the 3-link final solve on the plant); 1e-6 stops it in about 6.
        opts.SetOption(sid, "xtol_rel", NLOPT_WARM_XTOL if warm_start else 1e-8)
    return opts


_ITERATION_PATTERNS = {
    "ipopt": re.compile(r"Number of Iterations\.*:\s*(\d+)"),
}


def _iterations(name: str, log: Path) -> int | None:
    pattern = _ITERATION_PATTERNS.get(name)
    if pattern is None or not log.exists():
        return None
    found = pattern.findall(log.read_text(errors="replace"))
    return int(found[-1]) if found else None


class _IterationLimitFilter(logging.Filter):
    """Drops Drake's warning that IPOPT hit its iteration cap: the outcome's status says
    ``kIterationLimit`` already, and capped seeds are routine in the swing-up strategy."""

    def filter(self, record: logging.LogRecord) -> bool:
        return "exceeding the maximum iteration limit" not in record.getMessage()


SNOPT_CANNOT_IMPROVE = 41  # SNOPT's INFO 41: "current point cannot be improved"
ACCEPT_TOLERANCE = 1e-6  # constraint tolerance for accepting SNOPT's INFO 41


def solve_program(
    prog: MathematicalProgram, name: str, *, max_iterations: int = 500, tolerance: float = 1e-8,
    warm_start: bool = False,
    heartbeat: Callable[[int, float], None] | None = None,
    heartbeat_s: float = 2.0,
) -> SolveOutcome:
    """Solve ``prog`` from its initial guess with the solver ``name`` (already resolved).

    ``warm_start``: the initial guess is (nearly) optimal already; IPOPT then starts with
    a tiny barrier parameter (``IPOPT_WARM_START``) and NLopt stops at a relative step of
    ``NLOPT_WARM_XTOL`` with constraints held to ``NLOPT_WARM_CONSTRAINT_TOL`` (where
    ``tolerance`` is tighter); SNOPT needs no such hint.
    ``heartbeat(evaluations, elapsed_s)`` is called at most every ``heartbeat_s`` seconds
    during the solve.

    SNOPT ends with INFO 41 ("current point cannot be improved") when started at a point
    that is already optimal to within its precision, as the strategy's final stage can be.
    Such a result counts as a success only if every constraint of ``prog`` holds there to
    ``ACCEPT_TOLERANCE``; its status says so.
    """
    solver = SOLVERS[name]()
    count = [0]
    begin = time.perf_counter()
    last = [begin]

    def counted(_z):
        count[0] += 1
        if heartbeat is not None:
            now = time.perf_counter()
            if now - last[0] >= heartbeat_s:
                last[0] = now
                heartbeat(count[0], now - begin)

    prog.AddVisualizationCallback(counted, prog.decision_variables())
    quiet = _IterationLimitFilter()
    logging.getLogger("drake").addFilter(quiet)
    try:
        with tempfile.TemporaryDirectory(prefix="drake_acrobot_solver_") as tmp:
            log = Path(tmp) / f"{name}.log"
            options = _options(name, log, max_iterations, tolerance, warm_start)
            result = solver.Solve(prog, None, options)
            iterations = _iterations(name, log)
    finally:
        logging.getLogger("drake").removeFilter(quiet)
    status = result.get_solution_result().name
    success = bool(result.is_success())
    cost = None
    if (name == "snopt" and not success
            and result.get_solver_details().info == SNOPT_CANNOT_IMPROVE):
        constraints = prog.GetAllConstraints()
        start = prog.initial_guess()
        if prog.CheckSatisfied(constraints, result.GetSolution(), ACCEPT_TOLERANCE):
            success = True
            status = (f"{status} (SNOPT INFO 41: current point cannot be improved; every "
                      f"constraint holds to {ACCEPT_TOLERANCE:g}: accepted)")
        elif warm_start and np.all(np.isfinite(start)) and prog.CheckSatisfied(
                constraints, start, ACCEPT_TOLERANCE):
            # From an optimum SNOPT can stop at a point of its own that is slightly less
            # feasible than the one it started from: keep the start, which is optimal already.
            result.set_x_val(start)
            cost = float(sum(prog.EvalBinding(b, start)[0] for b in prog.GetAllCosts()))
            success = True
            status = (f"{status} (SNOPT INFO 41 from a warm start: kept the start, where every "
                      f"constraint holds to {ACCEPT_TOLERANCE:g})")
    return SolveOutcome(result, success, status, iterations, count[0], cost)
