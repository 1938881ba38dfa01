"""How the public checks judge: their inputs, properties and computed references.

:mod:`~adaptive_audit.exercises.catalog` declares what each check judges; this module
says how, as functions of the problem's parameters: a property of the answer where
one exists (Problem 3's ``V'``, Problem 4's mean-value identity, Problem 6's governed
loop), else a reference computed from the variant's parameters by the lesson's
formula or the library's experiment, never a stored value.
:func:`adaptive_audit.exercises.problems` joins the two.  It is what a student's
``check()`` cells run; the hidden checks, their inputs and the declared mutants are
the instructor's (the separate ``adaptive_audit_instructor`` package, see
:func:`adaptive_audit.exercises.instructor_module`).  The grader's sandbox leaves this
module out of the package a submission's kernel sees, as it leaves out the grader.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable
from typing import Any

import numpy as np

from adaptive_audit.exercises.catalog import rbf_unknown_function
from adaptive_audit.exercises.spec import Params, miss_in_words, parse_srepr

__all__ = ["PUBLIC_KEY", "excitation_matrix", "lyapunov_rate", "parse_expression",
           "mismatch_sup", "p9_audit", "p2_radius", "p3_escape", "p4_xi",
           "backstepping_rate_gap", "backstepping_law_accept", "governor_inputs",
           "governor_accept", "rbf_run"]


def parse_expression(data: dict[str, Any]) -> Any:
    """The sympy expression of an extracted answer (a number becomes a constant)."""
    import sympy

    if data.get("type") == "number":
        return sympy.Float(data["value"])
    if data.get("type") != "expression":
        raise ValueError(f"expected a sympy expression, got {data.get('type')}")
    expression = parse_srepr(data["value"])
    return expression.xreplace({s: sympy.Symbol(s.name) for s in expression.free_symbols})


def _symbols(names: str) -> Any:
    import sympy

    return sympy.symbols(names)


# -- Problem 1: exact cancellation (Section 4) ----------------------------------------------


def _p1_control(_: Params) -> Any:
    x, r, r_dot, k, t1h, t2h = _symbols("x r r_dot k theta1_hat theta2_hat")
    return r_dot - k * (x - r) - t1h * x - t2h * x**3


def _p1_law(index: int) -> Callable[[Params], Any]:
    def expected(_: Params) -> Any:
        x, r, gamma = _symbols(f"x r gamma{index}")
        return gamma * x ** (1 if index == 1 else 3) * (x - r)
    return expected


def lyapunov_rate(u: Any, law1: Any, law2: Any) -> Any:
    """``V'`` of Problem 1 for a control ``u`` and adaptation laws, simplified.

    ``V = e^2/2 + theta_tilde_1^2/(2 gamma1) + theta_tilde_2^2/(2 gamma2)`` along
    ``x' = theta1 x + theta2 x^3 + u`` with ``e = x - r``.
    """
    import sympy

    x, r, r_dot, t1, t2, t1h, t2h, g1, g2 = _symbols(
        "x r r_dot theta1 theta2 theta1_hat theta2_hat gamma1 gamma2")
    e = x - r
    e_dot = t1 * x + t2 * x**3 + u - r_dot
    return sympy.simplify(sympy.expand(e * e_dot - (t1 - t1h) * law1 / g1
                                       - (t2 - t2h) * law2 / g2))


# -- Problem 2: the ultimate bound (Section 5) -----------------------------------------------


def p2_radius(values: Params) -> float:
    from adaptive_audit.metrics import ultimate_bound_radius

    return ultimate_bound_radius(values["delta_bar"], values["k"], values["epsilon"])


def _p2_public_inputs(values: Params) -> list[tuple[float, float, float]]:
    """The problem's own values, and two with epsilon away from k."""
    return [(values["delta_bar"], values["k"], values["epsilon"]), (0.1, 3.0, 1.0),
            (0.4, 6.0, 9.0)]


# -- Problem 3: unmatched uncertainty -------------------------------------------------------


def p3_escape(values: Params) -> float:
    from adaptive_audit.plants.backstepping import simulate_strict_feedback

    run = simulate_strict_feedback("naive", theta=values["theta"], x0=(values["x1_0"], 0.0))
    return math.inf if run.divergence_time is None else float(run.divergence_time)


def _alpha() -> Any:
    x1, r, r_dot, theta_hat, c1 = _symbols("x1 r r_dot theta_hat c1")
    return r_dot - c1 * (x1 - r) - theta_hat * x1**2


def _p1_law_diagnosis(index: int) -> Callable[[dict[str, Any], Params], str | None]:
    """What a wrong adaptation law leaves in V': a theta_tilde term, named."""
    def diagnose(datas: dict[str, Any], _: Params) -> str | None:
        import sympy

        law = parse_expression(datas[f"theta{index}_hat_dot"])
        laws = [_p1_law(1)({}), _p1_law(2)({})]
        laws[index - 1] = law
        x, r, k = _symbols("x r k")
        rest = sympy.expand(lyapunov_rate(_p1_control({}), *laws) + k * (x - r) ** 2)
        if rest.has(sympy.Symbol(f"theta{index}")):
            return f"with it, V' still holds a theta{index}_tilde term"
        return None
    return diagnose


#: Problem 3's public states: (x1, x2, theta_hat, r, r_dot, r_ddot, c1, c2, gamma).
P3_PUBLIC_STATES = ((0.7, -0.3, 0.4, 0.2, 0.1, -0.05, 2.0, 2.0, 2.0),
                    (1.2, 0.5, -0.3, -0.1, 0.25, 0.1, 1.5, 3.0, 1.0),
                    (-0.8, 1.1, 1.3, 0.4, -0.2, 0.0, 2.5, 1.0, 4.0),
                    (0.3, 0.0, 0.0, 0.3, 0.0, 0.0, 1.0, 1.0, 0.5))


def backstepping_rate_gap(state: tuple[float, ...], u: float, theta_hat_dot: float,
                          theta: float) -> tuple[float, float]:
    """``V' + c1 z1^2 + c2 z2^2`` of Problem 3 at ``state`` for a true ``theta``, and
    the size of the terms it sums (for a relative tolerance).

    ``V = z1^2/2 + z2^2/2 + (theta - theta_hat)^2/(2 gamma)``, ``z1 = x1 - r``,
    ``z2 = x2 - alpha``, ``alpha = -c1 z1 - theta_hat x1^2 + r'`` (Section 6), along
    ``x1' = x2 + theta x1^2``, ``x2' = u``.
    """
    x1, x2, theta_hat, r, r_dot, r_ddot, c1, c2, gamma = state
    z1 = x1 - r
    z2 = x2 - (-c1 * z1 - theta_hat * x1**2 + r_dot)
    alpha_dot = ((-c1 - 2 * theta_hat * x1) * (x2 + theta * x1**2) - x1**2 * theta_hat_dot
                 + c1 * r_dot + r_ddot)
    terms = (z1 * (x2 + theta * x1**2 - r_dot), z2 * u, -z2 * alpha_dot,
             -(theta - theta_hat) * theta_hat_dot / gamma, c1 * z1**2, c2 * z2**2)
    return sum(terms), sum(abs(t) for t in terms)


def _pairs(outputs: Any, name: str, states: tuple[tuple[float, ...], ...]
           ) -> tuple[list[tuple[float, float]] | None, str]:
    """The student's (u, theta_hat_dot) at each state, or why they cannot be read."""
    if not isinstance(outputs, list) or len(outputs) != len(states):
        return None, f"`{name}` was not evaluated on every state"
    pairs = []
    for state, out in zip(states, outputs):
        call = f"{name}{tuple(state)}"
        if out.get("status") != "ok":
            return None, f"{call} raised {out.get('value')}"
        values = out.get("value")
        if out.get("type") != "array" or len(values) != 2 or \
                any(isinstance(v, str) for v in values):
            return None, f"{call} did not return two finite numbers (u, theta_hat_dot)"
        pairs.append((float(values[0]), float(values[1])))
    return pairs, ""


def backstepping_law_accept(check_id: str, states: tuple[tuple[float, ...], ...],
                            thetas: tuple[float, float]
                            ) -> Callable[[dict[str, Any], Params], tuple[bool, str]]:
    """A property check of Problem 3's law: ``V' = -c1 z1^2 - c2 z2^2`` at ``states``
    for both true ``thetas``; a failure names the kind of term that remains."""
    def accept(datas: dict[str, Any], values: Params) -> tuple[bool, str]:
        data = datas["backstepping_law"]
        if data.get("type") != "function":
            return False, "`backstepping_law` is not a function"
        outputs = data["value"].get(check_id)
        if outputs == "not attempted":
            return None, "`backstepping_law` is not attempted"  # type: ignore[return-value]
        pairs, why = _pairs(outputs, "backstepping_law", states)
        if pairs is None:
            return False, why
        wrong = []
        for state, (u, rate) in zip(states, pairs):
            gaps = [backstepping_rate_gap(state, u, rate, theta) for theta in thetas]
            if all(abs(g) <= 1e-8 * (1 + size) for g, size in gaps):
                continue
            depends = abs(gaps[0][0] - gaps[1][0]) > 1e-8 * (1 + gaps[0][1] + gaps[1][1])
            wrong.append((state, "a theta_tilde term remains (look at theta_hat_dot and the "
                                 "theta_hat_dot part of alpha')" if depends else
                          "a term without theta remains (look at u: the z1 z2 cross term, "
                          "-c2 z2, the r_dot and r_ddot parts of alpha')"))
        if not wrong:
            return True, f"V' = -c1 z1^2 - c2 z2^2 at all {len(states)} states"
        state, what = wrong[0]
        return False, (f"V' + c1 z1^2 + c2 z2^2 is not zero at {len(wrong)} of {len(states)} "
                       f"states, e.g. backstepping_law{tuple(state)}: {what}")
    return accept


# -- Problem 4: nonlinear parameterization (Section 7) ---------------------------------------


def p4_xi(values: Params) -> float:
    from adaptive_audit.plants.nonlinear_parameterization import mean_value_point

    return mean_value_point("exp", values["x"], values["theta"], values["theta_hat"])


def _xi_multiplier() -> Any:
    import sympy

    x, xi = _symbols("x xi")
    return x * sympy.exp(xi * x)


def _p4_identity(datas: dict[str, Any], values: Params) -> tuple[bool, str]:
    """The mean-value identity at the student's xi, and xi between the two values."""
    xi = datas["xi_value"].get("value")
    if datas["xi_value"].get("type") != "number" or isinstance(xi, str):
        return False, "`xi_value` must be a finite number"
    x, theta, theta_hat = values["x"], values["theta"], values["theta_hat"]
    low, high = sorted((theta_hat, theta))
    if not low < xi < high:
        return False, "`xi_value` must lie strictly between theta_hat and theta"
    left = math.exp(theta * x) - math.exp(theta_hat * x)
    right = x * math.exp(xi * x) * (theta - theta_hat)
    if abs(right - left) <= 1e-9 * abs(left):
        return True, "the identity holds at your xi"
    return False, f"at your xi, m(x, xi) (theta - theta_hat) {miss_in_words(right, left)}"


# -- Problem 5: the hidden actuator (Section 11) ---------------------------------------------


def _mismatch() -> Any:
    z, u_c = _symbols("z u_c")
    return z - u_c


def mismatch_sup(tau: float) -> float:
    """``sup |z - u_c|`` over the last 5 s of the hidden plant without disturbance."""
    from adaptive_audit import Configuration, residual_bound, simulate

    run = simulate(Configuration(actuator_time_constant=float(tau), disturbance_amplitude=0.0),
                   "hidden")
    return residual_bound(run, 5.0)


# -- Problem 6 and Section 9: the approximator ------------------------------------------------


@functools.lru_cache(maxsize=32)
def rbf_run(reference_amplitude: float, governor_radius: float | None) -> Any:
    """The RBF loop of notebook 07 (cached: the checks ask twice)."""
    from adaptive_audit.plants.approximation import GaussianNetwork, simulate_rbf_control

    network = GaussianNetwork.on_domain((-2.0, 2.0), 15)
    return simulate_rbf_control(rbf_unknown_function, network,
                                reference_amplitude=reference_amplitude,
                                governor_radius=governor_radius)


def _p6_escape(values: Params) -> float:
    run = rbf_run(values["reference_amplitude"], None)
    return math.inf if run.divergence_time is None else float(run.divergence_time)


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
        pairs, why = _pairs(outputs, "governor", tuple(inputs))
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


# -- Problem 7: persistent excitation ---------------------------------------------------------


def excitation_matrix(amplitude: float) -> np.ndarray:
    """``mean over a period of phi phi^T`` for ``phi = [x, x^3]``, ``x = A sin t``.

    With ``mean sin^2 = 1/2``, ``mean sin^4 = 3/8`` and ``mean sin^6 = 5/16``.
    """
    a = float(amplitude)
    return np.array([[a**2 / 2, 3 * a**4 / 8], [3 * a**4 / 8, 5 * a**6 / 16]])


# -- Problem 9: an audit of a new plant ------------------------------------------------------


@functools.lru_cache(maxsize=32)
def p9_audit(theta1: float, theta2: float, tau: float, scenario: str) -> Any:
    """The library's audit of Problem 9's plant (cached: the checks ask twice)."""
    from adaptive_audit import Configuration, audit_plant

    config = Configuration(basis=("sin(x)", "x|x|"), theta1=theta1, theta2=theta2,
                           actuator_time_constant=tau, disturbance_amplitude=0.0)
    return audit_plant(config, scenario)


#: Problem number to check id to the check's judging functions (``expected``,
#: ``inputs``, ``accept``, ``diagnose``), as :class:`~adaptive_audit.exercises.spec.Check`
#: takes them.
PUBLIC_KEY: dict[int, dict[str, dict[str, Callable[..., Any]]]] = {
    1: {"control": {"expected": _p1_control},
        "law1": {"expected": _p1_law(1), "diagnose": _p1_law_diagnosis(1)},
        "law2": {"expected": _p1_law(2), "diagnose": _p1_law_diagnosis(2)}},
    2: {"rho": {"expected": p2_radius},
        "best_epsilon": {"expected": lambda v: [v["k"], 1.5 * v["k"]],
                         "inputs": lambda v: [(v["k"],), (1.5 * v["k"],)]},
        "radius_public": {
            "expected": lambda v: [p2_radius(dict(zip(("delta_bar", "k", "epsilon"), a)))
                                   for a in _p2_public_inputs(v)],
            "inputs": _p2_public_inputs}},
    3: {"method": {"expected": lambda v: "backstepping"},
        "alpha": {"expected": lambda v: _alpha()},
        "law": {"inputs": lambda v: list(P3_PUBLIC_STATES),
                "accept": backstepping_law_accept("law", P3_PUBLIC_STATES, (0.5, -0.7))},
        "escape": {"inputs": lambda v: [(v["theta"], v["x1_0"])],
                   "expected": lambda v: [p3_escape(v)]}},
    4: {"multiplier": {"expected": lambda v: _xi_multiplier()},
        "xi_between": {"accept": _p4_identity}},
    5: {"mismatch": {"expected": lambda v: _mismatch()},
        "sup_public": {"expected": lambda v: [mismatch_sup(v["tau"])],
                       "inputs": lambda v: [(v["tau"],)]}},
    6: {"sufficient": {"expected": lambda v: False},
        "escape": {"expected": _p6_escape},
        "governor_public": {
            "inputs": lambda v: governor_inputs(((v["reference_amplitude"], 0.5),)),
            "accept": governor_accept("governor_public",
                                      lambda v: ((v["reference_amplitude"], 0.5),))}},
    7: {"matrix": {"expected": lambda v: excitation_matrix(v["amplitude"])},
        "constant": {"expected": lambda v: False}},
    8: {"b": {"expected": lambda v: v["a"] / v["xbar"] ** 2},
        "setpoint": {"expected": lambda v: False}},
    9: {"basis": {"expected": lambda v: ("sin(x)", "x|x|")},
        "count": {"expected": lambda v: 2.0},
        "k_tau": {"expected": lambda v: 3.0 * v["tau"]}},
}
