"""The design command's HTML report: the question, the ranked candidates, the rounds and
the candidates' predicted and verified curves."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..output.report import Section, write_report
from .problem import Problem
from .verify import DesignResult


def _curves(problem: Problem, result: DesignResult) -> list[dict]:
    """Predicted (final surrogate) and verified k/k0, R/R0 at the atlas's pressures for
    the verified candidates (or the three best when none is verified)."""
    shown = result.verifications[:4] or result.candidates[:3]
    p = np.array([0.0, *problem.pressures])
    out = []
    for i, c in enumerate(shown, 1):
        x = np.array([[c.ratios[n] for n in problem.surrogate.names]])
        curve: dict = {"label": f"{'verified' if c.verified else 'candidate'} {i}: t = "
                                f"{c.thickness:.3g} mm, R = {c.lengths()['R_mm']:.3g} mm",
                       "p": p}  # fmt: skip
        verified = c.verification if c.verification is not None and c.verification.ok else None
        for q in ("k_over_k0", "R_over_R0"):
            mean, std = [1.0], [0.0]
            for at in problem.pressures:
                m, s = problem.surrogate.predict(f"{q}@{at:g}", x)
                mean.append(float(m[0]))
                std.append(float(s[0]))
            curve[q] = {"mean": np.array(mean), "std": np.array(std)}
            if verified is not None:
                tp, k, r = verified.pressures_kpa, verified.stiffness, verified.radius
                v = k / k[0] if q == "k_over_k0" else r / r[0]
                curve[q]["verified"] = np.array([
                    v[np.isclose(tp, at)][0] if np.isclose(tp, at).any() else np.nan
                    for at in p])  # fmt: skip
        out.append(curve)
    return out


def write_design_report(folder: Path, problem: Problem, result: DesignResult, info: dict,
                        candidates: dict, verifications: dict) -> None:  # fmt: skip
    """``folder``/report.html (and design_curves.png beside it)."""
    from ..output.plots import plot_design

    png = Path(folder) / "design_curves.png"
    targets = [(t.quantity, t.pressure_kpa, t.low, t.high) for t in problem.targets
               if t.quantity in ("k_over_k0", "R_over_R0")]  # fmt: skip
    plot_design(_curves(problem, result), targets, png)
    verdict = ("The best candidate's prediction meets every target." if result.reachable else
               "No particle within the bounds meets every target by the atlas: the candidates "
               "are the closest reachable ones.")  # fmt: skip
    sections = [
        Section("Targets", " ; ".join(t.text for t in problem.targets) + ". " + verdict
                + " Pressures in kPa in the column names; k in N/mm, lengths in mm."),
        Section("Candidates", "Best first, ranked by the probability that every target is "
                "met under the surrogate's Gaussian predictions. predicted_std is the "
                "surrogate's standard deviation; verified is the full continuum model at "
                "the candidate's own t, compressed by the scaled protocol (closure t, steps "
                "0.175 t).", tables=[("candidates.csv", candidates)]),  # fmt: skip
        Section("Rounds", " ".join(result.rounds),
                tables=[("verifications.csv: every full-model run", verifications)]
                if verifications else []),  # fmt: skip
        Section("Curves", figures=[(png, "k/k0 and R/R0 against p: the surrogate's "
                                   "mean and 2-std band, the full model's values, the "
                                   "targets.")]),  # fmt: skip
    ]
    provenance = {k: v for k, v in info.items() if k not in ("rounds", "targets")}
    write_report(Path(folder) / "report.html", f"inflatables design: type {problem.kind}",
                 provenance, sections)  # fmt: skip
