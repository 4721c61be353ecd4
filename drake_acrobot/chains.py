"""Reference chains shipped under ``urdf/``, and Drake's own acrobot.

=================  ==========================================================================
name               chain
=================  ==========================================================================
``acrobot_2link``  the note's 2-link acrobot: 1 kg point masses at the tips of 1 m links
``acrobot_3link``  the note's 3-link acrobot (joints 2 and 3 actuated)
``chain_4link``    the same point-mass chain with 4 links (joints 2..4 actuated)
``chain_5link``    ... and with 5 links
``dfki_acrobot``   the DFKI double_pendulum project's acrobot, design C.1, model 1.0, as its
                   robustness leaderboard simulates it (elbow only, 6 N*m; damping, Coulomb
                   friction and motor inertia set to 0, as its ``sim_parameters.py`` does)
=================  ==========================================================================

Every one of them is ``acrobot_urdf(chain)``; a test keeps the shipped files equal to it
(regenerate with ``write_urdf(reference_chain(name), shipped_urdf_path(name))``).
Drake's ``examples/acrobot/Acrobot.urdf`` is not copied: :func:`drake_acrobot_urdf_path`
finds it in the installed ``drake`` wheel.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .params import AcrobotParams, default_params

# The DFKI project's identified parameters, design_C.1/model_1.0/model_parameters.yml
# (dfki-ric-underactuated-lab/double_pendulum). Its inertias are about the joint axes (its
# plant's M22 = I2); a URDF's are about the centre of mass, I - m r^2.
DFKI_C1_MODEL_1_0 = {
    "m": (0.5234602302310271, 0.6255677234174437),
    "l": (0.2, 0.3),
    "r": (0.2, 0.25569305436052964),
    "I": (0.031887199591513114, 0.05086984812807257),
    "g": 9.81,
    "tl": (0.0, 6.0),  # the leaderboard's: elbow only, 6 N*m
}


def dfki_acrobot() -> AcrobotParams:
    """The DFKI acrobot (design C.1, model 1.0) as its robustness leaderboard simulates it."""
    p = DFKI_C1_MODEL_1_0
    about_com = tuple(i - m * r * r for i, m, r in zip(p["I"], p["m"], p["r"], strict=True))
    return AcrobotParams(masses=p["m"], lengths=p["l"], com=p["r"], inertias=about_com,
                         gravity=p["g"], actuated_joints=(2,), torque_limit=p["tl"][1])


def is_dfki_acrobot(params: AcrobotParams, rtol: float = 1e-9) -> bool:
    """Whether ``params`` is the DFKI acrobot to within ``rtol`` (its URDF, read back through
    Drake, differs from :func:`dfki_acrobot` in the last bits of the inertias)."""
    want, got = dfki_acrobot().to_dict(), params.to_dict()
    for key, value in want.items():
        other = got.get(key)
        if isinstance(value, (list, float)):
            a, b = np.atleast_1d(np.asarray(value, float)), np.atleast_1d(np.asarray(other, float))
            if a.shape != b.shape or not np.allclose(a, b, rtol=rtol, atol=0.0):
                return False
        elif value != other:
            return False
    return True


def reference_chain(name: str) -> AcrobotParams:
    """One of the chains in the module docstring's table, by name."""
    chains = {"acrobot_2link": lambda: default_params(2),
              "acrobot_3link": lambda: default_params(3),
              "chain_4link": lambda: default_params(4), "chain_5link": lambda: default_params(5),
              "dfki_acrobot": dfki_acrobot}
    if name not in chains:
        from .errors import ParameterError

        raise ParameterError(f"unknown reference chain {name!r}; choose one of "
                             f"{', '.join(chains)}")
    return chains[name]()


REFERENCE_CHAINS = ("acrobot_2link", "acrobot_3link", "chain_4link", "chain_5link",
                    "dfki_acrobot")


def shipped_urdf_path(name: str | int) -> Path:
    """Path of ``urdf/<name>.urdf`` in the source tree (an int n: ``acrobot_{n}link``)."""
    if isinstance(name, int):
        name = f"acrobot_{name}link"
    return Path(__file__).resolve().parent.parent / "urdf" / f"{name}.urdf"


def drake_acrobot_urdf_path() -> Path:
    """Drake's own ``examples/acrobot/Acrobot.urdf``, from the installed ``drake`` wheel."""
    from pydrake.common import FindResourceOrThrow

    return Path(FindResourceOrThrow("drake/examples/acrobot/Acrobot.urdf"))
