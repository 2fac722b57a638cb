"""Why pinflex's figures differ from the paper's: the notes of a reproduction's results.md.

docs/results.md argues each difference at length; the generated report carries the same
reasons, each note written from the run's own figures (``results.json``'s case entries) and
only when the run shows what the note explains:

- torques beyond the limit only in the end layers (cases 3 and 4): :func:`end_layer_measures`
  gives the times of the peaks and the largest torque between the layers;
- two cases that are one problem (5 and 6 in the constrained formulation: with the rigid tip on
  the path, the elastic tip's error is |delta| itself, so w_e weighs delta^2 like w_phi);
- the constrained deflection's first peak, late beside the paper's 0.12 s;
- the weights the paper does not give (cases 1-3, 5-7) and J's units (case 8).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from .cases import PAPER_GIVES_WEIGHTS

__all__ = ["END_SHARE", "end_layer_measures", "notes"]

#: The end layers, as a share of the duration at each end: the torques' spikes of cases 3 and
#: 4 last about 10 ms of 3 s; 5 % keeps their tails out of the figures "between the ends".
END_SHARE = 0.05


def end_layer_measures(t: np.ndarray, tau: np.ndarray) -> dict:
    """The duration T (s); per joint, the time of the largest |tau_i| (s) and the largest
    |tau_i| between the end layers, on [t_0 + s T, t_end - s T] with s = :data:`END_SHARE`
    (N m). ``t`` (n_t,) s, ``tau`` (n_t, N) N m."""
    t, size = np.asarray(t, dtype=float), np.abs(np.asarray(tau, dtype=float))
    span = t[-1] - t[0]
    inside = (t >= t[0] + END_SHARE * span) & (t <= t[-1] - END_SHARE * span)
    return {"duration_s": float(span), "torque_peak_times_s": t[np.argmax(size, axis=0)].tolist(),
            "max_torque_between_ends_Nm": size[inside].max(axis=0).tolist()}


def notes(results: dict) -> list[str]:
    """The notes (Markdown list items' text) that the run in ``results`` (what
    :func:`pinflex.paper.reproduction.reproduce` returns) calls for, in case order."""
    solved = {e["case"]: e for e in results["cases"] if e.get("metrics") and
              e.get("status") == "converged"}
    found: list[str] = []
    for note in _NOTES:
        found += note(solved, results)
    return found


def _fmt(values: list[float], digits: int = 3) -> str:
    return ", ".join(f"{v:.{digits}g}" for v in values)


def _end_layer_torques(solved: dict, results: dict) -> list[str]:
    """Torques beyond the limit at the ends only: the layers the paper's mesh cannot see."""
    lines = []
    for k, e in solved.items():
        m, weights = e["metrics"], e.get("weights", {})
        if "torque_peak_times_s" not in m or not any(v > 0 for v in m["torque_violation_Nm"]):
            continue
        duration = m["duration_s"]
        near = [min(s, duration - s) <= END_SHARE * duration for s in m["torque_peak_times_s"]]
        if not all(near) or weights.get("w_v", 0.0) <= weights.get("w_tau", np.inf):
            continue  # the layers of a speed-dominated cost; case 1's torques are another story
        lines.append(
            f"Case {k}'s torques peak at {_fmt(m['max_torque_Nm'])} N m at t = "
            f"{', '.join(f'{s:.3f}' for s in m['torque_peak_times_s'])} s, in the end layers; between "
            f"{END_SHARE * duration:g} and {(1 - END_SHARE) * duration:g} s they stay within "
            f"{_fmt(m['max_torque_between_ends_Nm'], 2)} N m. With the speed weighted "
            f"w_v / w_tau = {weights['w_v'] / weights['w_tau']:g} times the torque, the optimum "
            "reaches its cruising speed almost at once: the layers are about B sqrt(w_tau / w_v) "
            "thick, milliseconds, which the paper's 100 uniform nodes (30 ms apart) cannot see, "
            "and the paper's torques within 0.06 N m are not this cost's optimum (a hard limit, "
            "`PointToPoint(..., torque_limit=0.06)`, gives the trade-off within it).")
    return lines


def _same_problem(solved: dict, results: dict) -> list[str]:
    """Constrained path cases whose weights differ only in how w_phi and w_e share delta^2."""
    if results["settings"].get("formulation", "constrained") != "constrained":
        return []
    path = {k: e for k, e in solved.items() if "w_e" in e.get("weights", {})}
    lines = []
    for k, a in path.items():
        for j, b in path.items():
            wa, wb = a["weights"], b["weights"]
            if j <= k or wa["w_tau"] != wb["w_tau"] or wa["w_phi"] + wa["w_e"] != wb["w_phi"] + wb["w_e"]:
                continue
            ma, mb = a["metrics"], b["metrics"]
            lines.append(
                f"Cases {k} and {j} are one problem in the constrained formulation: with the rigid "
                "tip held on the path, the elastic tip's error is |delta| itself (the deflection "
                "is at right angles to the last link), so w_e weighs delta^2 like w_phi, and "
                f"w_phi + w_e = {wa['w_phi'] + wa['w_e']:g}, w_tau = {wa['w_tau']:g} in both. They "
                f"give J = {ma['cost']:.6g} and {mb['cost']:.6g}, max |delta| "
                f"{ma['max_deflection_mm']:.2f} and {mb['max_deflection_mm']:.2f} mm; no choice "
                "of weights separates tracking from deflection there (`--formulation elastic` "
                "does).")
    return lines


def _late_first_peak(solved: dict, results: dict) -> list[str]:
    """The constrained deflection's first peak, against the paper's early overshoot."""
    if results["settings"].get("formulation", "constrained") != "constrained":
        return []
    peaks = {k: e["metrics"].get("first_deflection_peak_s") for k, e in solved.items()
             if "first_deflection_peak_s" in e.get("paper", {})}
    late = {k: v for k, v in peaks.items() if v is not None and v > 2 * 0.12}
    if not late:
        return []
    return [f"The first deflection peak comes at {_fmt(list(late.values()))} s (cases "
            f"{', '.join(map(str, late))}), not the paper's 0.12 s: with the rigid tip on the "
            "path the arm cannot move ahead of it, and the arc starts with zero acceleration, so "
            "the deflection follows the path's own acceleration."]


def _unknown_weights(solved: dict, results: dict) -> list[str]:
    """The cases whose weights pinflex chose, and J's units."""
    chosen = [k for k in solved if k not in PAPER_GIVES_WEIGHTS]
    lines = []
    if chosen:
        lines.append(f"The paper gives weights only for cases {', '.join(map(str, PAPER_GIVES_WEIGHTS))}; "
                     f"those of cases {', '.join(map(str, chosen))} are pinflex's (the dominant "
                     "term carrying most of J, see the weights in the figures' titles), so their "
                     "figures compare in kind, not in value.")
    if 8 in solved and "cost" in solved[8].get("paper", {}):
        lines.append(f"Case 8's J is {solved[8]['metrics']['cost']:.4g} against the paper's "
                     f"{solved[8]['paper']['cost']:g}: the paper gives neither the units of its "
                     "deflection and error nor its path timing law (pinflex: metres, quintic).")
    return lines


_NOTES: tuple[Callable[[dict, dict], list[str]], ...] = (
    _end_layer_torques, _same_problem, _late_first_peak, _unknown_weights)
