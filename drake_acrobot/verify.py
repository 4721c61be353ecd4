"""Cross-check the package's equations of motion against Drake's ``MultibodyPlant``.

Two models are checked, each term at seeded random states against the plant loaded from the
chain's URDF:

* the chain's own model (:class:`~drake_acrobot.dynamics.ChainDynamics`, which the package
  plans with), for any chain: the one given, or the note's chain and random chains with
  centres of mass, inertias, damping, axes and actuators of their own;
* the note's hand-derived equations (:mod:`drake_acrobot.equations`), where they apply (the
  point-mass acrobots of 2 and 3 links).

============== ================================== ==========================================
term           model                              plant
============== ================================== ==========================================
mass_matrix    ``M(q)``                           ``CalcMassMatrix``
bias           ``C(q, v) v``                      ``CalcBiasTerm``
gravity        ``tau_g(q)``                       ``CalcGravityGeneralizedForces``
damping        ``-b v``                           ``CalcForceElementsContribution``
actuation      ``B``                              ``MakeActuationMatrix``
xdot           ``f(x, u)``                        ``EvalTimeDerivatives``
jacobian       ``df/dx``, ``df/du`` (analytic)    autodiff of ``EvalTimeDerivatives``
kinetic        ``T(q, v)``                        ``CalcKineticEnergy``
potential      ``U(q)``                           ``CalcPotentialEnergy``
============== ================================== ==========================================

The error of a term is ``max|model - plant| / max|plant|`` (max-norm, relative; absolute
where the plant's value is 0), worst over all samples.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from pydrake.autodiffutils import ExtractGradient, InitializeAutoDiff
from pydrake.multibody.tree import MultibodyForces

from . import equations as eq
from .dynamics import ChainDynamics
from .errors import ProblemError
from .params import AcrobotParams, check_link_count, default_params
from .plant import load_acrobot

TERMS = ("mass_matrix", "bias", "gravity", "damping", "actuation", "xdot", "jacobian",
         "kinetic", "potential")
NOTE_TERMS = ("mass_matrix", "bias", "gravity", "actuation", "xdot", "kinetic", "potential")
DEFAULT_TOLERANCE = 1e-10
STATES_PER_PARAMETER_SET = 10
MAX_SAMPLES = 20_000
PROGRESS_S = 2.0  # s of wall time between progress lines


@dataclass(frozen=True)
class VerifyReport:
    """Worst relative error per term, for the chain's model (``worst``) and, where they apply,
    the note's equations (``note``, else None); ``passed`` when all are <= ``tolerance``."""

    n_links: int
    samples: int
    parameter_sets: int
    seed: int
    tolerance: float
    worst: dict[str, float]
    note: dict[str, float] | None

    @property
    def passed(self) -> bool:
        every = list(self.worst.values()) + list((self.note or {}).values())
        return all(err <= self.tolerance for err in every)

    def to_dict(self) -> dict:
        return {"n_links": self.n_links, "samples": self.samples,
                "parameter_sets": self.parameter_sets, "seed": self.seed,
                "tolerance": self.tolerance, "model": self.worst, "note_equations": self.note,
                "passed": self.passed}


def relative_error(model, plant) -> float:
    """``max|model - plant| / max|plant|`` (absolute error where the plant's value is 0)."""
    model, plant = np.atleast_1d(model), np.atleast_1d(plant)
    scale = float(np.max(np.abs(plant))) if plant.size else 0.0
    diff = float(np.max(np.abs(model - plant))) if plant.size else 0.0
    return diff / scale if scale > 0.0 else diff


def random_params(rng: np.random.Generator, n_links: int, *, point_masses: bool = True
                  ) -> AcrobotParams:
    """Masses in [0.2, 5] kg, lengths in [0.2, 3] m, g in [1, 20] m/s^2; unless
    ``point_masses``, also centres of mass in [-0.3, 1.2] link lengths, inertias about them in
    [0, 0.5] m l^2, damping in [0, 0.5] N*m*s/rad, random axes and actuated joints."""
    masses = rng.uniform(0.2, 5.0, n_links)
    lengths = rng.uniform(0.2, 3.0, n_links)
    common = dict(masses=tuple(masses), lengths=tuple(lengths),
                  gravity=float(rng.uniform(1.0, 20.0)))
    if point_masses:
        return AcrobotParams(**common)
    actuated = tuple(int(j) for j in np.flatnonzero(rng.random(n_links) < 0.6) + 1) or (n_links,)
    return AcrobotParams(
        **common, com=tuple(lengths * rng.uniform(-0.3, 1.2, n_links)),
        inertias=tuple(masses * lengths**2 * rng.uniform(0.0, 0.5, n_links)),
        damping=tuple(rng.uniform(0.0, 0.5, n_links)),
        axes=tuple(int(a) for a in rng.choice([-1, 1], n_links)), actuated_joints=actuated)


class _Plant:
    """A chain's plant (double and autodiff) and contexts, for repeated comparisons: from the
    URDF generated for ``params``, or from ``urdf_text`` (a user's file the chain was read
    from)."""

    def __init__(self, params: AcrobotParams, urdf_text: str | None = None):
        if urdf_text is None:
            model = load_acrobot(params=params)
        else:
            model = load_acrobot(urdf_text=urdf_text, gravity=params.gravity)
        if sorted(model.actuated_joints) != list(params.actuated_joints):
            raise ProblemError(f"the plant actuates joints {model.actuated_joints}, the chain "
                               f"{params.actuated_joints}")
        # The plant's inputs in its actuators' order (a file may list them in any order).
        self.order = [params.actuated_joints.index(j) for j in model.actuated_joints]
        self.plant = model.plant
        self.context = self.plant.CreateDefaultContext()
        self.ad = self.plant.ToAutoDiffXd()
        self.ad_context = self.ad.CreateDefaultContext()
        self.forces = MultibodyForces(self.plant)

    def set(self, x, u) -> None:
        self.plant.SetPositionsAndVelocities(self.context, x)
        self.plant.get_actuation_input_port().FixValue(self.context, np.asarray(u)[self.order])

    def actuation_matrix(self) -> np.ndarray:
        """B with its columns in the chain's input order."""
        return self.plant.MakeActuationMatrix()[:, np.argsort(self.order)]

    def jacobian(self, x, u) -> np.ndarray:
        """d xdot / d(x, u) by Drake's autodiff, (2n, 2n + n_u), u in the chain's order."""
        z = InitializeAutoDiff(np.r_[x, np.asarray(u)[self.order]])
        self.ad.SetPositionsAndVelocities(self.ad_context, z[: len(x)])
        self.ad.get_actuation_input_port().FixValue(self.ad_context, z[len(x):])
        J = ExtractGradient(self.ad.EvalTimeDerivatives(self.ad_context).CopyToVector())
        return np.hstack([J[:, : len(x)], J[:, len(x):][:, np.argsort(self.order)]])


def compare_model(params: AcrobotParams, plant: _Plant, x, u) -> dict[str, float]:
    """Relative error of each term of the chain's model at one state ``x`` and input ``u``."""
    n = params.n_links
    q, v = x[:n], x[n:]
    model = ChainDynamics(params)
    plant.set(x, u)
    p, c = plant.plant, plant.context
    p.CalcForceElementsContribution(c, plant.forces)
    _, A, B = model.dynamics_and_jacobians(x[None, :], u[None, :])
    return {
        "mass_matrix": relative_error(model.mass_matrix(q), p.CalcMassMatrix(c)),
        "bias": relative_error(model.bias_term(q, v), p.CalcBiasTerm(c)),
        "gravity": relative_error(model.gravity_torque(q), p.CalcGravityGeneralizedForces(c)),
        "damping": relative_error(model.damping_torque(v), plant.forces.generalized_forces()),
        "actuation": relative_error(model.B, plant.actuation_matrix()),
        "xdot": relative_error(model.dynamics(x, u), p.EvalTimeDerivatives(c).CopyToVector()),
        "jacobian": relative_error(np.hstack([A[0], B[0]]), plant.jacobian(x, u)),
        "kinetic": relative_error(model.kinetic_energy(q, v), p.CalcKineticEnergy(c)),
        "potential": relative_error(model.potential_energy(q), p.CalcPotentialEnergy(c)),
    }


def compare_note(params: AcrobotParams, plant: _Plant, x, u) -> dict[str, float]:
    """Relative error of each of the note's hand-derived terms at one state."""
    n = params.n_links
    q, v = x[:n], x[n:]
    plant.set(x, u)
    p, c = plant.plant, plant.context
    return {
        "mass_matrix": relative_error(eq.mass_matrix(params, q), p.CalcMassMatrix(c)),
        "bias": relative_error(eq.bias_term(params, q, v), p.CalcBiasTerm(c)),
        "gravity": relative_error(eq.gravity_torque(params, q),
                                  p.CalcGravityGeneralizedForces(c)),
        "actuation": relative_error(eq.actuation_matrix(params), plant.actuation_matrix()),
        "xdot": relative_error(eq.dynamics(params, x, u), p.EvalTimeDerivatives(c).CopyToVector()),
        "kinetic": relative_error(eq.kinetic_energy(params, q, v), p.CalcKineticEnergy(c)),
        "potential": relative_error(eq.potential_energy(params, q), p.CalcPotentialEnergy(c)),
    }


def verify_equations(
    *, n_links: int = 2, samples: int = 200, seed: int = 0, tolerance: float = DEFAULT_TOLERANCE,
    params: AcrobotParams | None = None, urdf_text: str | None = None,
    progress: Callable[[str], None] | None = None,
) -> VerifyReport:
    """Compare every term with the plant at ``samples`` random states.

    With ``params``, every state is of that chain (compared with the plant of ``urdf_text``,
    the file it was read from, if given). Without, the states are spread over
    ``ceil(samples / 10)`` parameter sets of ``n_links`` links: the note's chain first, then
    random chains (:func:`random_params`), alternately point-mass ones (for which the note's
    equations are checked too, at 2 and 3 links) and general ones. States: q in [-pi, pi]
    rad, v in [-5, 5] rad/s, u in [-10, 10] N*m. ``progress`` (optional) hears how many are
    done, every 2 s.
    """
    n_links = check_link_count(params.n_links if params is not None else n_links)
    if isinstance(samples, bool) or not isinstance(samples, int) or not 1 <= samples <= MAX_SAMPLES:
        raise ProblemError(f"samples must be an integer from 1 to {MAX_SAMPLES}, got {samples!r}")
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise ProblemError(f"seed must be an integer >= 0, got {seed!r}")
    rng = np.random.default_rng(seed)
    worst = dict.fromkeys(TERMS, 0.0)
    note = dict.fromkeys(NOTE_TERMS, 0.0)
    noted = False
    sets = -(-samples // STATES_PER_PARAMETER_SET)
    done, last = 0, time.perf_counter()
    for k in range(sets):
        if params is not None:
            chain = params
        elif k == 0:
            chain = default_params(n_links)
        else:
            chain = random_params(rng, n_links, point_masses=k % 2 == 1)
        plant = _Plant(chain, urdf_text if params is not None else None)
        with_note = chain.point_masses and n_links in (2, 3)
        for _ in range(min(STATES_PER_PARAMETER_SET, samples - done)):
            x = np.concatenate([rng.uniform(-np.pi, np.pi, n_links), rng.uniform(-5, 5, n_links)])
            u = rng.uniform(-10.0, 10.0, chain.n_inputs)
            u = np.clip(u, -chain.effort_limits, chain.effort_limits)  # the plant clamps there
            for term, err in compare_model(chain, plant, x, u).items():
                worst[term] = max(worst[term], err)
            if with_note:
                noted = True
                for term, err in compare_note(chain, plant, x, u).items():
                    note[term] = max(note[term], err)
            done += 1
        if progress is not None and time.perf_counter() - last >= PROGRESS_S:
            last = time.perf_counter()
            progress(f"verified {done} of {samples} states")
    return VerifyReport(n_links, samples, sets, seed, tolerance, worst, note if noted else None)


def format_report(report: VerifyReport) -> str:
    """Human-readable table of the worst error per term."""
    lines = [
        f"{report.n_links}-link chain vs MultibodyPlant: {report.samples} states over "
        f"{report.parameter_sets} parameter set(s) (seed {report.seed})",
        f"{'term':<12} {'model':>12} {'note':>12}  ok (<= {report.tolerance:g})",
    ]
    for term in TERMS:
        err = report.worst[term]
        note = report.note.get(term) if report.note else None
        ok = err <= report.tolerance and (note is None or note <= report.tolerance)
        note_text = "-" if note is None else f"{note:.3e}"
        lines.append(f"{term:<12} {err:>12.3e} {note_text:>12}  {'yes' if ok else 'NO'}")
    if report.note is None:
        lines.append("(the note's equations cover its point-mass acrobots of 2 and 3 links only)")
    lines.append("PASS" if report.passed else "FAIL: some terms disagree with the plant")
    return "\n".join(lines)
