"""Direct collocation: a problem as an NLP (:class:`HermiteSimpson`, its row groups in
:mod:`.rows`) and IPOPT on it (:func:`run_ipopt`)."""

from .hermite_simpson import HermiteSimpson
from .ipopt import run_ipopt

__all__ = ["HermiteSimpson", "run_ipopt"]
