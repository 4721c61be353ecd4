"""The note's printed formulas against the plant: the errata in docs/errata.md are exactly
the printed entries that disagree, and each listed correction agrees."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest
from pydrake.multibody.tree import MultibodyForces

from drake_acrobot import AcrobotParams, load_acrobot
from drake_acrobot.verify import random_params, relative_error

from .note_printed import ENTRIES

ERRATA = Path(__file__).resolve().parent.parent / "docs" / "errata.md"
AGREE, DISAGREE = 1e-10, 1e-3
SAMPLES = 200


def plant_quantity(name: str, plant, context, qdd, u_full):
    """What the plant says each printed entry should equal."""
    if name == "kinetic":
        return plant.CalcKineticEnergy(context)
    if name == "potential":
        return plant.CalcPotentialEnergy(context)
    if name == "gravity":
        return plant.CalcGravityGeneralizedForces(context)
    if name == "mass_matrix":
        return plant.CalcMassMatrix(context)
    if name.startswith("mass_matrix_"):
        i, j = int(name[-2]) - 1, int(name[-1]) - 1
        return plant.CalcMassMatrix(context)[i, j]
    if name == "bias":
        return plant.CalcBiasTerm(context)
    if name.startswith("bias_"):
        return plant.CalcBiasTerm(context)[int(name[-1]) - 1]
    if name.startswith("inverse_dynamics_"):
        # M qdd + C v - tau_g: CalcInverseDynamics leaves gravity to the caller.
        tau = plant.CalcInverseDynamics(context, qdd, MultibodyForces(plant))
        tau = tau - plant.CalcGravityGeneralizedForces(context)
        return tau[int(name[-1]) - 1]
    if name == "first_order":
        # [qdot; C v + M vdot] = [qdot; tau_g + u]: both sides of the note's Mass(q) xdot = f.
        v = plant.GetVelocities(context)
        return np.concatenate([v, plant.CalcGravityGeneralizedForces(context) + u_full])
    raise KeyError(name)


def worst_errors(entry_id: str, which: int, seed: int = 0) -> float:
    """Worst relative error of ENTRIES[entry_id][which] over SAMPLES seeded states."""
    n = int(entry_id[0])
    quantity, fn = ENTRIES[entry_id][0], ENTRIES[entry_id][which]
    rng = np.random.default_rng(seed)
    worst = 0.0
    for k in range(SAMPLES // 10):
        base = random_params(rng, n) if k else AcrobotParams(masses=(1.0,) * n, lengths=(1.0,) * n)
        params = AcrobotParams(masses=base.masses, lengths=base.lengths, gravity=base.gravity,
                               actuated_joints=tuple(range(1, n + 1)))
        plant = load_acrobot(params=params).plant
        context = plant.CreateDefaultContext()
        for _ in range(10):
            q, v = rng.uniform(-np.pi, np.pi, n), rng.uniform(-5, 5, n)
            # The 2-link first-order form is printed for the passive system only.
            u = rng.uniform(-10, 10, n) if n == 3 else np.zeros(n)
            qdd = rng.uniform(-10, 10, n)
            plant.SetPositionsAndVelocities(context, np.concatenate([q, v]))
            plant.get_actuation_input_port().FixValue(context, u)
            if quantity == "first_order":
                qdd = plant.EvalTimeDerivatives(context).CopyToVector()[n:]
            ref = plant_quantity(quantity, plant, context, qdd, u)
            worst = max(worst, relative_error(fn(params, q, v, qdd, u), ref))
    return worst


def listed_errata() -> dict[str, float]:
    """entry id -> documented disagreement, parsed from docs/errata.md."""
    text = ERRATA.read_text()
    found = re.findall(
        r"^## E\d+\. `([^`]+)`.*?^- disagreement: ([0-9.e+-]+)", text, re.M | re.S
    )
    return {entry: float(size) for entry, size in found}


@pytest.mark.parametrize("entry_id", sorted(ENTRIES))
def test_printed_entry_is_listed_exactly_when_it_disagrees(entry_id):
    err = worst_errors(entry_id, 1)
    listed = listed_errata()
    if entry_id in listed:
        assert err > DISAGREE, f"{entry_id} is listed as an erratum but agrees ({err:.2e})"
        assert err == pytest.approx(listed[entry_id], rel=0.05), "documented size is stale"
    else:
        assert err < AGREE, f"{entry_id} disagrees with the plant ({err:.2e}) but is not listed"


@pytest.mark.parametrize("entry_id", sorted(listed_errata()))
def test_listed_correction_agrees(entry_id):
    assert ENTRIES[entry_id][2] is not None, f"{entry_id} has no corrected form"
    assert worst_errors(entry_id, 2) < AGREE


def test_errata_document_lists_something():
    assert len(listed_errata()) >= 5
