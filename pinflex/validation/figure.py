"""The validation's figure and files: the deflections side by side, their differences, JSON."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from ..io.atomic import atomic_path, write_json

__all__ = ["save_validation", "validation_figure"]


def validation_figure(validation) -> Figure:
    """Top: delta (mm) of the reference and of each column over the motion and the window after
    it (the end T dashed); bottom: each column's delta - delta_ref (mm)."""
    figure = Figure(figsize=(8.0, 6.0), layout="constrained")
    FigureCanvasAgg(figure)
    top, bottom = figure.subplots(2, 1, sharex=True)
    t = validation.t
    if validation.reference is not None and validation.reference.ok:
        ref = validation.reference
        top.plot(t, 1e3 * ref.delta, color="black", lw=2.0,
                 label=f"Exudyn, {ref.elements} ANCF elements")
        for column in validation.columns:
            top.plot(t, 1e3 * column.delta, lw=1.0, ls="--",
                     label=f"{column.name} ({100 * column.relative:.2f} % of peak)")
            bottom.plot(t, 1e3 * (column.delta - ref.delta), lw=1.0, label=column.name)
    for ax in (top, bottom):
        ax.axvline(validation.duration, color="grey", ls=":", lw=1.0)
        ax.grid(True, alpha=0.3)
    top.set_ylabel("tip deflection delta (mm)")
    bottom.set_ylabel("pinflex - Exudyn (mm)")
    bottom.set_xlabel("t (s); joints held after the dotted line")
    top.set_title(f"{validation.label or 'validation'}: {validation.status}", fontsize=10)
    if validation.columns:
        top.legend(fontsize=8)
        bottom.legend(fontsize=8)
    return figure


def save_validation(validation, stem: str | Path) -> list[Path]:
    """``stem``.json and ``stem``.png, each written atomically; the paths."""
    stem = Path(stem)
    json_path = write_json(stem.with_suffix(".json"), validation.to_json(), default=_plain)
    png_path = stem.with_suffix(".png")
    with atomic_path(png_path) as partial:
        validation_figure(validation).savefig(partial, dpi=110)
    return [json_path, png_path]


def _plain(value: object) -> object:
    if isinstance(value, np.generic):
        return value.item()
    raise TypeError(f"not JSON: {type(value).__name__}")
