"""Exceptions raised by pinflex.

Every error that a user can cause (a bad model file, a bad argument) is a
:class:`PinflexError`, so that ``except pinflex.PinflexError`` catches them all and
the command line can turn them into a one-line message with exit status 2.
"""

from __future__ import annotations


class PinflexError(Exception):
    """Base class of every error pinflex raises on purpose."""


class ModelError(PinflexError, ValueError):
    """The arm description (URDF, its ``<pinflex>`` element or a parameter table) is unusable."""


class InputError(PinflexError, ValueError):
    """An argument passed to the API has the wrong shape, type or value."""


class ConvergenceWarning(UserWarning):
    """A solver returned a result that did not converge; its ``converged`` flag is False."""
