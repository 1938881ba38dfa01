"""Problem 6 and Section 9: the RBF loop on its domain, and a student's reference governor.

The governor is judged by a property (:func:`governor_accept`): sampled along the
references, it must be a continuous static map that keeps ``|r_g| <= 2``, passes
small references, never speeds the reference up and returns the derivative of
``r_g``; driven by it, notebook 07's RBF loop must keep ``|x| <= 2``.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from adaptive_audit.exercises.catalog import rbf_unknown_function
from adaptive_audit.exercises.declarations import Params
from adaptive_audit.exercises.public.reading import read_pairs

__all__ = ["GOVERNOR_STEP", "GOVERNOR_SMALL", "GOVERNOR_PASS",
           "governor_inputs", "governor_accept"]


#: Problem 6's governor: the sampling step of the references [s], the small references
#: it must pass through, and how far from them.
GOVERNOR_STEP, GOVERNOR_SMALL, GOVERNOR_PASS = 0.02, 0.5, 0.05


def governor_inputs(references: tuple[tuple[float, float], ...]) -> list[tuple[float, float]]:
    """``(r, r_dot)`` along each reference ``A sin(w t)`` over the run's 40 s."""
    t = np.arange(0.0, 40.0 + GOVERNOR_STEP / 2, GOVERNOR_STEP)
    return [(float(a * np.sin(w * s)), float(a * w * np.cos(w * s)))
            for a, w in references for s in t]


def governor_accept(check_id: str, references: Callable[[Params], tuple[tuple[float, float],
                                                                           ...]]
                    ) -> Callable[[dict[str, Any], Params], tuple[bool, str]]:
    """A property check of a student's governor on ``references(params)``.

    For each reference: the values are finite, ``|r_g| <= 2`` and ``|r_g_dot|`` never
    exceeds the largest ``|r_dot|``; small references pass (``|r_g - r| <= 0.05``
    where ``|r| <= 0.5``); ``r_g_dot`` is the derivative of ``r_g`` (finite
    differences agree on 98 % of the steps) and ``r_g`` has no jumps (no step moves it
    by more than the step times the largest rate, with 5 % to spare); and the RBF loop
    of notebook 07, driven by ``r_g`` (cubic Hermite interpolation of the samples and
    their rates), runs to the end and keeps ``|x| <= 2`` at every sample.
    """
    def accept(datas: dict[str, Any], values: Params) -> tuple[bool, str]:
        from scipy.interpolate import CubicHermiteSpline

        from adaptive_audit.plants.approximation import GaussianNetwork, simulate_rbf_control

        data = datas["governor"]
        if data.get("type") != "function":
            return False, "`governor` is not a function"
        outputs = data["value"].get(check_id)
        if outputs == "not attempted":
            return None, "`governor` is not attempted"  # type: ignore[return-value]
        chosen = references(values)
        inputs = governor_inputs(chosen)
        pairs, why = read_pairs(outputs, "governor", tuple(inputs))
        if pairs is None:
            return False, why.replace("(u, theta_hat_dot)", "(r_g, r_g_dot)")
        samples = len(inputs) // len(chosen)
        t = np.arange(samples) * GOVERNOR_STEP
        for index, (a, w) in enumerate(chosen):
            raw = np.array(inputs[index * samples:(index + 1) * samples])
            got = np.array(pairs[index * samples:(index + 1) * samples])
            where = f"on the reference {a:g} sin({w:g} t)"
            if not np.isfinite(got).all():
                return False, f"{where}, your governor returned a value that is not finite"
            if np.any(np.abs(got[:, 0]) > 2.0):
                return False, f"{where}, your governed reference leaves |r_g| <= 2"
            if np.any(np.abs(got[:, 1]) > np.max(np.abs(raw[:, 1])) + 1e-9):
                return False, (f"{where}, your governor makes the reference faster than it "
                               "is (|r_g_dot| above the largest |r_dot|)")
            small = np.abs(raw[:, 0]) <= GOVERNOR_SMALL
            if np.any(np.abs(got[small, 0] - raw[small, 0]) > GOVERNOR_PASS):
                return False, (f"{where}, your governor moves references with |r| <= "
                               f"{GOVERNOR_SMALL:g} by more than {GOVERNOR_PASS:g}")
            slope = np.diff(got[:, 0]) / GOVERNOR_STEP
            mean_rate = (got[1:, 1] + got[:-1, 1]) / 2
            agree = np.abs(slope - mean_rate) <= 0.05 * (1 + np.abs(mean_rate))
            if agree.mean() < 0.98:
                return False, (f"{where}, r_g_dot is not the time derivative of r_g on "
                               f"{100 * (1 - agree.mean()):.0f} % of the steps")
            jump = np.abs(np.diff(got[:, 0])) > 1.05 * GOVERNOR_STEP * np.max(
                np.abs(got[:, 1])) + 1e-9
            if jump.any():
                first = float(t[1:][jump][0])
                return False, (f"{where}, r_g jumps near t = {first:.2f} s: a governed "
                               "reference must be continuous")
            spline = CubicHermiteSpline(t, got[:, 0], got[:, 1])
            rate = spline.derivative()
            run = simulate_rbf_control(
                rbf_unknown_function, GaussianNetwork.on_domain((-2.0, 2.0), 15),
                reference=lambda s, spline=spline, rate=rate: (spline(s), rate(s)))
            if not run.completed:
                return False, (f"{where}, the loop could not be integrated with your "
                               "governor's reference")
            peak = float(np.max(np.abs(run.x)))
            if run.diverged or not peak <= 2.0:
                first = float(run.time[np.argmax(np.abs(run.x) > 2.0)])
                return False, (f"{where}, x leaves |x| <= 2 at t = {first:.2f} s with your "
                               "governor")
        return True, f"x stays in |x| <= 2 on {len(chosen)} reference(s)"
    return accept
