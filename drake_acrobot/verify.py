"""Cross-check the hand-derived equations against Drake's ``MultibodyPlant``.

At seeded random states and random valid parameters, each hand-derived term is
compared with the plant loaded from the generated URDF:

============== ======================================= ==================================
term           hand-derived (``equations``)            plant
============== ======================================= ==================================
mass_matrix    ``M(q)``                                ``CalcMassMatrix``
bias           ``C(q, v) v``                           ``CalcBiasTerm``
gravity        ``tau_g(q)``                            ``CalcGravityGeneralizedForces``
actuation      ``B``                                   ``MakeActuationMatrix``
xdot           ``f(x, u)``                             ``EvalTimeDerivatives``
kinetic        ``T(q, v)``                             ``CalcKineticEnergy``
potential      ``U(q)``                                ``CalcPotentialEnergy``
============== ======================================= ==================================

The error of a term is ``max|hand - plant| / max|plant|`` (max-norm, relative),
worst over all samples.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from . import equations as eq
from .errors import ProblemError
from .params import AcrobotParams, check_link_count, default_params
from .plant import load_acrobot

TERMS = ("mass_matrix", "bias", "gravity", "actuation", "xdot", "kinetic", "potential")
DEFAULT_TOLERANCE = 1e-10
STATES_PER_PARAMETER_SET = 10


@dataclass(frozen=True)
class VerifyReport:
    """Worst relative error per term; ``passed`` when all are <= ``tolerance``."""

    n_links: int
    samples: int
    parameter_sets: int
    seed: int
    tolerance: float
    worst: dict[str, float]

    @property
    def passed(self) -> bool:
        return all(err <= self.tolerance for err in self.worst.values())

    def to_dict(self) -> dict:
        return {**asdict(self), "passed": self.passed}


def relative_error(hand, plant) -> float:
    """``max|hand - plant| / max|plant|`` (absolute error where the plant's value is 0)."""
    hand, plant = np.atleast_1d(hand), np.atleast_1d(plant)
    scale = float(np.max(np.abs(plant)))
    diff = float(np.max(np.abs(hand - plant)))
    return diff / scale if scale > 0.0 else diff


def random_params(rng: np.random.Generator, n_links: int) -> AcrobotParams:
    """Masses in [0.2, 5] kg, lengths in [0.2, 3] m, g in [1, 20] m/s^2."""
    return AcrobotParams(
        masses=tuple(rng.uniform(0.2, 5.0, n_links)),
        lengths=tuple(rng.uniform(0.2, 3.0, n_links)),
        gravity=float(rng.uniform(1.0, 20.0)),
    )


def compare_at(params: AcrobotParams, plant, context, x, u) -> dict[str, float]:
    """Relative error of each term at one state ``x`` and input ``u``."""
    n = params.n_links
    q, v = x[:n], x[n:]
    plant.SetPositionsAndVelocities(context, x)
    plant.get_actuation_input_port().FixValue(context, u)
    return {
        "mass_matrix": relative_error(eq.mass_matrix(params, q), plant.CalcMassMatrix(context)),
        "bias": relative_error(eq.bias_term(params, q, v), plant.CalcBiasTerm(context)),
        "gravity": relative_error(
            eq.gravity_torque(params, q), plant.CalcGravityGeneralizedForces(context)
        ),
        "actuation": relative_error(eq.actuation_matrix(params), plant.MakeActuationMatrix()),
        "xdot": relative_error(
            eq.dynamics(params, x, u), plant.EvalTimeDerivatives(context).CopyToVector()
        ),
        "kinetic": relative_error(
            eq.kinetic_energy(params, q, v), plant.CalcKineticEnergy(context)
        ),
        "potential": relative_error(
            eq.potential_energy(params, q), plant.CalcPotentialEnergy(context)
        ),
    }


def verify_equations(
    *, n_links: int = 2, samples: int = 200, seed: int = 0, tolerance: float = DEFAULT_TOLERANCE
) -> VerifyReport:
    """Compare every hand-derived term with the plant at ``samples`` random states.

    The states (q in [-pi, pi] rad, v in [-5, 5] rad/s, u in [-10, 10] N*m) are
    spread over ``ceil(samples / 10)`` parameter sets: the note's defaults first,
    then random valid parameters (see :func:`random_params`).
    """
    check_link_count(n_links)
    if samples < 1:
        raise ProblemError(f"samples must be >= 1, got {samples}")
    rng = np.random.default_rng(seed)
    worst = dict.fromkeys(TERMS, 0.0)
    sets = -(-samples // STATES_PER_PARAMETER_SET)
    done = 0
    for k in range(sets):
        params = default_params(n_links) if k == 0 else random_params(rng, n_links)
        plant = load_acrobot(params=params).plant
        context = plant.CreateDefaultContext()
        for _ in range(min(STATES_PER_PARAMETER_SET, samples - done)):
            x = np.concatenate([rng.uniform(-np.pi, np.pi, n_links), rng.uniform(-5, 5, n_links)])
            u = rng.uniform(-10.0, 10.0, params.n_inputs)
            for term, err in compare_at(params, plant, context, x, u).items():
                worst[term] = max(worst[term], err)
            done += 1
    return VerifyReport(n_links, samples, sets, seed, tolerance, worst)


def format_report(report: VerifyReport) -> str:
    """Human-readable table of the worst error per term."""
    lines = [
        f"{report.n_links}-link acrobot: hand-derived equations vs MultibodyPlant, "
        f"{report.samples} states over {report.parameter_sets} parameter sets (seed {report.seed})",
        f"{'term':<12} {'worst rel. error':>17}  ok (<= {report.tolerance:g})",
    ]
    for term in TERMS:
        err = report.worst[term]
        lines.append(f"{term:<12} {err:>17.3e}  {'yes' if err <= report.tolerance else 'NO'}")
    lines.append("PASS" if report.passed else "FAIL: some terms disagree with the plant")
    return "\n".join(lines)
