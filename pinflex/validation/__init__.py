"""Validation of pinflex's beam against an independent, geometrically exact one (Exudyn).

:func:`validate` replays a solution's joint motion on Exudyn's ANCF cable (the optional extra
``pip install 'pinflex[validate]'``) and reports the tip deflection side by side
(:class:`Validation`). A layer of its own, between viz and paper (docs/architecture.md).
"""

from .validation import Column, Validation, validate

__all__ = ["Column", "Validation", "validate"]
