"""Errors raised for the user.

Every error the package raises on bad input is a ``ValueError`` subclass carrying
one sentence that names the problem. The command-line tool prints that sentence
on one line and exits with code 2.
"""


class AcrobotError(ValueError):
    """Base class for input errors from drake_acrobot."""


class ParameterError(AcrobotError):
    """Invalid physical parameters (masses, lengths, gravity, actuation)."""


class UrdfError(AcrobotError):
    """A URDF that cannot be parsed or that does not describe a planar acrobot."""


class ProblemError(AcrobotError):
    """Invalid trajectory-optimization or simulation settings."""


class SolverUnavailableError(AcrobotError):
    """A solver was asked for by name but is unknown or not available here."""


class OutputError(AcrobotError):
    """An output folder that cannot be written, or that holds a user's files."""
