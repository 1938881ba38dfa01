"""The exercise set: the lesson's Problems 1-6 (Section 18) and three more, as declared.

This module says what each problem asks (its parameters and their sound ranges, the
answers to define and the checks that judge them, with points and hints, and the
points of the hidden checks) and nothing of the answers.  A public check judges a
property of the answer (an identity, a Lyapunov derivative, a scaling) or, where none
can be checked without the value, only its form, for no points: every value is judged
by a hidden check.  How the public checks judge is in
:mod:`adaptive_audit.exercises.public`, which
:func:`adaptive_audit.exercises.problems` joins to these declarations, and the hidden
checks are the instructor's (``adaptive_audit_instructor``).  It is the part of the
exercise set that the grader's sandbox shows a submission's kernel.
"""

from __future__ import annotations

from adaptive_audit.exercises.spec import Answer, Check, Problem
from adaptive_audit.plants.nonlinearities import approximation_target

__all__ = ["public_problems", "rbf_unknown_function", "P1_SYMBOLS"]

P1_SYMBOLS = ("x", "r", "r_dot", "k", "gamma1", "gamma2", "theta1_hat", "theta2_hat")


#: ``f(x) = sin 2x + x^3 / 4``, the function notebook 07's network learns (Problem 6).
rbf_unknown_function = approximation_target


#: Problem 3's options: the methods of the course a student picks from.
P3_OPTIONS = ("backstepping", "certainty-equivalence cancellation", "high-gain feedback",
              "Nussbaum gain", "sigma-modification", "dead zone")


def _p2_sound(values: dict[str, float]) -> str | None:
    if not 0 < values["epsilon"] < 2 * values["k"]:
        return (f"epsilon = {values['epsilon']:g} with k = {values['k']:g}: Young's bound "
                "needs 0 < epsilon < 2 k.")
    return None


def public_problems() -> tuple[Problem, ...]:
    """The nine problems with their public checks (declarations: no answer key)."""
    return (
        Problem(1, "Exact cancellation", "Section 4", {}, {}, (
            Answer("u", "expression", "the control law u(x, r, r_dot) as a sympy expression",
                   P1_SYMBOLS),
            Answer("theta1_hat_dot", "expression", "the adaptation law for theta1_hat",
                   P1_SYMBOLS),
            Answer("theta2_hat_dot", "expression", "the adaptation law for theta2_hat",
                   P1_SYMBOLS),
        ), (
            Check("control", "u", 2, "e' = -k e + theta_tilde^T phi with your u",
                  hint="Section 4: write e' = x' - r_dot with your u and compare it with "
                       "-k e + theta_tilde^T phi(x)"),
            Check("law1", "theta1_hat_dot", 1, "V' keeps no theta1_tilde term",
                  hint="Section 4: collect the theta1_tilde terms of V' and choose "
                       "theta1_hat' so that they vanish"),
            Check("law2", "theta2_hat_dot", 1, "V' keeps no theta2_tilde term",
                  hint="Section 4: collect the theta2_tilde terms of V' and choose "
                       "theta2_hat' so that they vanish"),
        ), hidden_points={"u": 2}, statement=(
            "For x' = theta1 x + theta2 x^3 + u with unknown constants theta1, theta2, "
            "tracking error e = x - r and V = e^2/2 + theta1_tilde^2/(2 gamma1) + "
            "theta2_tilde^2/(2 gamma2), theta_tilde_i = theta_i - theta_i_hat: give a "
            "control law u and adaptation laws theta1_hat', theta2_hat' that make "
            "V' = -k e^2. Write them as sympy expressions in the symbols x, r, r_dot, k, "
            "gamma1, gamma2, theta1_hat, theta2_hat.")),
        Problem(2, "Ultimate bound", "Section 5",
                {"delta_bar": 0.2, "k": 4.0, "epsilon": 4.0},
                {"delta_bar": (0.05, 0.5), "k": (2.0, 8.0), "epsilon": (0.5, 3.5)}, (
            Answer("rho", "number", "the radius outside which the bound on V' is negative "
                   "(units of e)", significant=4),
            Answer("best_epsilon", "function",
                   "best_epsilon(k) -> the epsilon that makes the radius smallest, your own "
                   "code", significant=4, implement=True),
            Answer("radius", "function", "radius(delta_bar, k, epsilon) -> float, your own "
                   "code", significant=4, implement=True),
        ), (
            Check("rho", "rho", 0, "the form of rho: a positive number (its value is "
                  "judged hidden)", hint="Section 5: a radius is a positive length in e"),
            Check("best_epsilon", "best_epsilon", 0, "best_epsilon() returns a weight "
                  "inside (0, 2 k) at the problem's k and one more gain",
                  hint="Section 5: Young's bound needs 0 < epsilon < 2 k"),
            Check("radius_public", "radius", 0, "radius() scales as a radius: "
                  "proportional to delta_bar, halved when k and epsilon double",
                  hint="Section 5: use the function's arguments, not the problem's "
                  "numbers; e' = -k e + ... + Delta makes Delta a rate of e"),
        ), hidden_points={"rho": 2, "radius": 3, "best_epsilon": 2}, statement=(
            "Problem 1's error equation gains a residual: e' = -k e + theta_tilde^T phi + "
            "Delta with |Delta| <= Delta_bar. Young's inequality with weight epsilon, "
            "0 < epsilon < 2 k, bounds V'. With Delta_bar = {delta_bar}, k = {k} and "
            "epsilon = {epsilon}: compute the radius rho outside which that bound on V' is "
            "negative; write best_epsilon(k), the epsilon that makes the radius smallest; "
            "and write radius(delta_bar, k, epsilon) for any such values. Write the two "
            "functions yourself (numpy): a result computed by calling adaptive_audit earns "
            "nothing."),
            constraint=_p2_sound),
        Problem(3, "Unmatched uncertainty", "Sections 6 and 18",
                {"theta": 1.0, "x1_0": 1.5}, {"theta": (0.8, 1.4), "x1_0": (1.4, 2.0)}, (
            Answer("structural_method", "choice", "the course's method for this structure",
                   options=P3_OPTIONS,
                   synonyms={"adaptive backstepping": "backstepping",
                             "integrator backstepping": "backstepping",
                             "recursive backstepping": "backstepping",
                             "backstepping design": "backstepping",
                             "adaptive backstepping control": "backstepping",
                             "strict-feedback backstepping": "backstepping",
                             "certainty equivalence": "certainty-equivalence cancellation",
                             "one-step cancellation": "certainty-equivalence cancellation",
                             "Nussbaum": "Nussbaum gain", "high gain": "high-gain feedback",
                             "sigma modification": "sigma-modification",
                             "leakage": "sigma-modification"}),
            Answer("virtual_control", "expression",
                   "alpha(x1, r, r_dot, theta_hat, c1): the virtual control for x2",
                   ("x1", "r", "r_dot", "theta_hat", "c1")),
            Answer("backstepping_law", "function",
                   "backstepping_law(x1, x2, theta_hat, r, r_dot, r_ddot, c1, c2, gamma) -> "
                   "(u, theta_hat_dot), your own code", implement=True),
            Answer("naive_escape_time", "function",
                   "naive_escape_time(theta, x1_0) -> when |x1| first reaches 50 under the "
                   "naive design, from your own simulation", implement=True, within=0.005,
                   unit="s"),
        ), (
            Check("method", "structural_method", 0, "one of the options (which one is "
                  "judged hidden)", hint="Sections 6 and 18: pick from the listed options"),
            Check("alpha", "virtual_control", 2,
                  "z1' = -c1 z1 + theta_tilde x1^2 + z2 with your alpha",
                  hint="Section 6: write z1' with x2 = alpha + z2 and ask that no "
                       "theta_hat term and a -c1 z1 term remain"),
            Check("law", "backstepping_law", 2,
                  "V' = -c1 z1^2 - c2 z2^2 at four states, whatever theta is, with z2 = "
                  "x2 - alpha for your alpha", uses=("backstepping_law", "virtual_control"),
                  hint="Section 6: differentiate alpha along x1' = x2 + theta x1^2 and the "
                       "estimate; choose theta_hat' to remove every theta_tilde term of V' "
                       "and u to leave -c2 z2 and cancel the z1 z2 term"),
            Check("escape", "naive_escape_time", 0,
                  "naive_escape_time at the problem's theta and x1(0) returns a positive "
                  "time or math.inf (its value is judged hidden)",
                  hint="Sections 6 and 18: return a time in seconds, or math.inf if |x1| "
                       "never reaches 50 within 20 s"),
        ), hidden_points={"structural_method": 1, "backstepping_law": 2,
                          "naive_escape_time": 3}, statement=(
            "For x1' = x2 + theta x1^2, x2' = u with theta unknown to the controller: "
            "(a) pick the course's method that exploits this structure, one of: "
            + ", ".join(P3_OPTIONS) + "; (b) give its first virtual control alpha(x1, r, "
            "r_dot, theta_hat, c1) for x2, with z1 = x1 - r; (c) write backstepping_law(x1, "
            "x2, theta_hat, r, r_dot, r_ddot, c1, c2, gamma) returning the pair (u, "
            "theta_hat_dot) that makes V = z1^2/2 + z2^2/2 + (theta - theta_hat)^2/"
            "(2 gamma), z2 = x2 - alpha with your alpha, decrease as V' = -c1 z1^2 - "
            "c2 z2^2 for every theta; (d) write naive_escape_time(theta, x1_0): simulate "
            "the naive one-step cancellation u = -theta_hat x1^2 - k1 z1 - k2 (x2 - r_dot) "
            "+ r_ddot, theta_hat' = gamma x1^2 z1 (k1 = k2 = 2, gamma = 2) from x1(0) = "
            "x1_0, x2(0) = 0, theta_hat(0) = 0, with r = 0.5 sin(0.5 t), and return the "
            "first time |x1| reaches 50 within 20 s (math.inf if never). Your numbers: "
            "theta = {theta}, x1(0) = {x1_0}. Write (c) and (d) yourself with numpy and "
            "scipy: a result computed by calling adaptive_audit earns nothing.")),
        Problem(4, "Nonlinear parameterization", "Section 7",
                {"theta": 2.0, "theta_hat": 1.0, "x": 0.5},
                {"theta": (1.5, 3.0), "theta_hat": (0.2, 1.2), "x": (0.2, 1.0)}, (
            Answer("multiplier", "expression",
                   "d/dtheta exp(theta x) at theta = xi, as a sympy expression",
                   ("x", "xi")),
            Answer("xi_value", "number", "the mean-value point xi for the problem's values",
                   significant=4),
        ), (
            Check("multiplier", "multiplier", 2, "the mean-value multiplier m(x, xi)",
                  hint="Section 7: differentiate f(x, theta) in theta and evaluate at xi"),
            Check("xi_between", "xi_value", 1, "your xi satisfies the mean-value identity "
                  "with your multiplier", uses=("xi_value", "multiplier"),
                  hint="Section 7: solve f(x, theta) - f(x, theta_hat) = m(x, xi) "
                       "(theta - theta_hat) for xi"),
        ), hidden_points={"xi_value": 2}, statement=(
            "For f(x, theta) = exp(theta x) the mean-value theorem writes f(x, theta) - "
            "f(x, theta_hat) = m(x, xi) (theta - theta_hat) with xi between theta_hat "
            "and theta. Give the multiplier m(x, xi) as a sympy expression in x and xi, "
            "and the number xi for x = {x}, theta = {theta}, theta_hat = {theta_hat}.")),
        Problem(5, "Hidden actuator", "Section 11", {"tau": 0.12}, {"tau": (0.03, 0.3)}, (
            Answer("mismatch", "expression", "Delta_a in terms of z and u_c", ("z", "u_c")),
            Answer("mismatch_sup", "function",
                   "mismatch_sup(tau) -> sup |z - u_c| over the last 5 s, from your own "
                   "simulation", implement=True, significant=4),
        ), (
            Check("mismatch", "mismatch", 1, "x' = f(x) + u_c + Delta_a with your Delta_a",
                  hint="Section 11: add and subtract the commanded input in x' = f(x) + z"),
            Check("sup_public", "mismatch_sup", 0, "mismatch_sup at the problem's tau "
                  "returns a positive number (its value is judged hidden)",
                  hint="Section 11: a sup of |z - u_c| is a number above zero"),
        ), hidden_points={"mismatch_sup": 4}, statement=(
            "The controller is derived for x' = f(x) + u_c; the plant is x' = f(x) + z "
            "with the actuator tau z' = -z + u_c. Give the mismatch Delta_a of the nominal "
            "error equation as a sympy expression in z and u_c. Then write "
            "mismatch_sup(tau), with your own simulation (numpy and scipy: a result "
            "computed by calling adaptive_audit earns nothing), of the case study's "
            "hidden-actuator loop without disturbance: x' = theta1 x + theta2 x^3 + z, "
            "tau z' = -z + u_c, u_c = -theta1_hat x - theta2_hat x^3 + r_dot - k e, "
            "theta1_hat' = gamma1 x e, theta2_hat' = gamma2 x^3 e, e = x - r, "
            "r = 0.6 sin(0.5 t), theta1 = 0.8, theta2 = -0.4, k = 3, gamma1 = 4, "
            "gamma2 = 1.5, x(0) = 0.25, theta_hat(0) = z(0) = 0, over 20 s; return "
            "sup |z - u_c| over 15 <= t <= 20, sampled every 0.001 s. Your tau is {tau} s.")),
        Problem(6, "Approximation domain", "Section 9", {"reference_amplitude": 3.0},
                {"reference_amplitude": (2.6, 3.4)}, (
            Answer("sufficient", "boolean",
                   "is a small validation error on |x| <= 2 sufficient for stability?"),
            Answer("escape_time", "number", "when the RBF loop leaves |x| < 20",
                   within=0.002, unit="s"),
            Answer("governor", "function",
                   "governor(r, r_dot) -> (r_g, r_g_dot): the governed reference and its "
                   "time derivative, your own code", implement=True),
        ), (
            Check("sufficient", "sufficient", 0, "a boolean (its value is judged hidden)",
                  hint="Section 9: answer True or False"),
            Check("escape", "escape_time", 0, "a positive time (its value is judged hidden)",
                  hint="Section 9: the first time |x| reaches 20, in seconds"),
            Check("governor_public", "governor", 1,
                  "your governor on the problem's reference: |x| <= 2, small references "
                  "pass, r_g_dot is the derivative of r_g",
                  hint="Section 9: the state follows the governed reference with a "
                       "tracking error, so the governed reference must stay inside |x| <= 2 "
                       "with a margin, change smoothly, and come with its own derivative"),
        ), hidden_points={"sufficient": 1, "escape_time": 1, "governor": 2}, statement=(
            "A Gaussian network of 15 centres on |x| <= 2 "
            "(GaussianNetwork.on_domain((-2, 2), 15)) learns f(x) = sin 2x + x^3/4 "
            "(adaptive_audit.exercises.catalog.rbf_unknown_function) in the adaptive loop "
            "of notebook 07 (simulate_rbf_control: k = 3, gamma = 20, W_hat(0) = 0, "
            "x(0) = 0, r = A sin(0.5 t), 40 s). (a) Is a small validation error on "
            "|x| <= 2 sufficient for stability (a bool)? (b) With the reference amplitude "
            "A = {reference_amplitude}, when does the state first reach |x| = 20 (the run's "
            "escape threshold), in seconds? (c) Write a reference governor governor(r, "
            "r_dot) -> (r_g, r_g_dot), with your own code (calls into adaptive_audit earn "
            "nothing): a static map (no state of its own) that the loop follows instead of "
            "r. It must keep |x| <= 2 for references of any amplitude and frequencies up "
            "to about 1 rad/s, keep |r_g| <= 2, pass small references through "
            "(|r_g - r| <= 0.05 where |r| <= 0.5), never make the reference faster "
            "(|r_g_dot| <= the largest |r_dot|), change continuously, and return in "
            "r_g_dot the time derivative of r_g. The grader samples it every 0.02 s along "
            "references you have not seen and runs the loop on them.")),
        Problem(7, "Persistent excitation", "Section 4", {"amplitude": 0.6},
                {"amplitude": (0.3, 1.5)}, (
            Answer("excitation", "array",
                   "mean over one period of phi phi^T, phi = [x, x^3], x = A sin t (2x2)",
                   significant=6),
            Answer("lambda_min", "number", "its smallest eigenvalue", significant=4),
            Answer("constant_reference_pe", "boolean",
                   "is phi persistently exciting when r is constant?"),
        ), (
            Check("matrix", "excitation", 0, "a symmetric positive semi-definite 2x2 "
                  "matrix (its entries are judged hidden)",
                  hint="Section 4: an average of phi phi^T is symmetric and has no "
                       "negative eigenvalue"),
            Check("lambda_min_form", "lambda_min", 0, "a number (its value is judged hidden)",
                  hint="Section 4: the smallest eigenvalue, a real number"),
            Check("constant", "constant_reference_pe", 0, "a boolean (its value is judged "
                  "hidden)", hint="Section 4: answer True or False"),
        ), hidden_points={"excitation": 2, "lambda_min": 1, "constant_reference_pe": 1},
            statement=(
            "With perfect tracking, x(t) = r(t) = A sin t with A = {amplitude}. For the "
            "regressor phi = [x, x^3]: compute the 2x2 average of phi phi^T over one "
            "period, its smallest eigenvalue, and say whether phi is persistently "
            "exciting when the reference is a constant instead (a bool).")),
        Problem(8, "Indistinguishability", "Section 8", {"a": 1.0, "xbar": 0.5},
                {"a": (0.5, 2.0), "xbar": (0.3, 1.0)}, (
            Answer("b_equivalent", "number",
                   "b for which x' = b x^3 + u matches x' = a x + u at x = xbar",
                   significant=4),
            Answer("difference", "function", "difference(x) -> a x - b x^3 with that b "
                   "(judged with b to b_equivalent's precision)"),
            Answer("setpoint_distinguishes", "boolean",
                   "does holding x at xbar tell the two plants apart?"),
        ), (
            Check("b", "b_equivalent", 0, "a finite number (its value is judged hidden)",
                  hint="Section 8: b is a real number"),
            Check("difference_matches", "difference", 0,
                  "difference(x) is a x - b x^3 with your own b_equivalent",
                  uses=("difference", "b_equivalent"),
                  hint="Section 8: use your b_equivalent in difference"),
            Check("setpoint", "setpoint_distinguishes", 0, "a boolean (its value is judged "
                  "hidden)", hint="Section 8: answer True or False"),
        ), hidden_points={"b_equivalent": 2, "difference": 1, "setpoint_distinguishes": 1},
            statement=(
            "Plant A is x' = a x + u with a = {a}; plant B is x' = b x^3 + u. A "
            "controller regulates the state at xbar = {xbar}. Give the b for which both "
            "plants have the same vector field at xbar, write difference(x) = a x - "
            "b x^3 with that b, and say whether holding x at xbar tells the plants apart "
            "(a bool).")),
        Problem(9, "A structural audit of a new plant", "Section 10",
                {"theta1": 0.5, "theta2": -0.3, "tau": 0.05},
                {"theta1": (0.3, 0.9), "theta2": (-0.5, -0.1), "tau": (0.02, 0.1)}, (
            Answer("basis", "set", "the plant's known functions of x, as strings"),
            Answer("unknown_coefficients", "number", "how many coefficients are unknown"),
            Answer("k_tau", "number", "k tau for the lesson's k = 3 and the actuator's tau",
                   significant=4),
            Answer("identified_lag", "number",
                   "the actuator time constant the audit identified online for the version "
                   "with the actuator (your verdicts count with it)", significant=3,
                   unit="s"),
            Answer("justified_matched", "boolean",
                   "the library's verdict for the plant without the actuator"),
            Answer("justified_hidden", "boolean", "the verdict with the actuator"),
        ), (
            Check("basis", "basis", 0, "distinct functions of x that can be read (which "
                  "ones is judged hidden)",
                  hint="Section 10, question 1: write each as in Python or sympy, once"),
            Check("count", "unknown_coefficients", 0, "a positive number (its value is "
                  "judged hidden)", hint="Section 10, question 1: a count"),
            Check("k_tau", "k_tau", 0, "a positive number (its value is judged hidden)",
                  hint="Section 11: a product of a gain and a time constant"),
            Check("identified", "identified_lag", 0, "a positive time (its value is "
                  "judged hidden)", hint="Section 11: the audit's identification holds it"),
            Check("verdict_matched", "justified_matched", 0, "a boolean (its value is judged "
                  "hidden)", hint="Section 10: the audit's verdict is True or False"),
            Check("verdict_hidden", "justified_hidden", 0, "a boolean (its value is judged "
                  "hidden)", hint="Section 10: the audit's verdict is True or False"),
        ), hidden_points={"basis": 1, "unknown_coefficients": 1, "k_tau": 1,
                          "identified_lag": 1, "justified_matched": 1,
                          "justified_hidden": 1}, statement=(
            "A new plant: x' = theta1 sin x + theta2 x|x| + u with unknown theta1, theta2 "
            "(the simulation uses theta1 = {theta1}, theta2 = {theta2}), and a second "
            "version whose input passes through an actuator tau z' = -z + u_c with "
            "tau = {tau} s. Give the plant's known functions of x as strings (any Python or "
            "sympy spelling, any order), the number of unknown coefficients and k tau "
            "for the lesson's k = 3; then run the library's audit on both versions "
            "(audit_plant(Configuration(basis=..., theta1=..., theta2=..., "
            "actuator_time_constant=tau, disturbance_amplitude=0.0), scenario) with "
            "scenario 'matched' and 'hidden'; basis takes two of the names in "
            "adaptive_audit.models.BASIS_FUNCTIONS) and report its verdicts "
            "(justified_matched, justified_hidden) and, for the version with the actuator, "
            "the time constant it identified online (identified_lag, the audit's "
            "identification.lag, in seconds): the verdicts count only with the lag of "
            "the same audit.")),
    )
