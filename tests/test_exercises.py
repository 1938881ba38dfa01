"""The exercise set: declared checks, their expected values, grading, student notebooks.

Expected values here come from hand derivations, quadrature and root finding, and
the lesson's printed solutions, not from the catalog's own formulas.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import nbformat
import numpy as np
import pytest
import sympy as sp
from scipy.integrate import quad
from scipy.optimize import brentq

from adaptive_audit.exercises import (
    NOT_ATTEMPTED,
    answer,
    check,
    describe,
    extract_answers,
    grade,
    grade_answers,
    manifest,
    parameters,
    problem,
    problems,
)
from adaptive_audit.exercises.notebooks import strip_solutions, student_notebook
from adaptive_audit.exercises.spec import parse_srepr

ROOT = Path(__file__).resolve().parent.parent


def results_of(number, namespace, params=None, hidden=True):
    item = problem(number, hidden=hidden)
    values = parameters(number, {number: params or {}})
    return {r.check: r for r in grade_answers(item, extract_answers(item, namespace, values),
                                              values, hidden=hidden)}


def test_the_declaration_is_complete():
    items = problems()
    assert [p.number for p in items] == list(range(1, 10))
    for item in items:
        assert item.points > 0
        assert any(c.hidden for c in item.checks), f"problem {item.number} has no hidden check"
        assert any(not c.hidden for c in item.checks)
        for name, (low, high) in item.ranges.items():
            assert (low < high and low <= item.parameters[name] <= high) or name == "epsilon"
    assert not any(c.hidden for p in problems(hidden=False) for c in p.checks)


def test_problem_2_is_the_lessons_number():
    # Section 18: rho = 0.2 / sqrt(2 * 4 * (4 - 2)) = 0.05.
    good = {"rho": 0.05, "best_epsilon": lambda k: k,
            "radius": lambda d, k, e: d / math.sqrt(2 * e * (k - e / 2))}
    assert all(r.passed for r in results_of(2, good).values())
    off = results_of(2, {**good, "rho": 0.051})
    # the public check sees only the form; the hidden one the value, with a hint
    assert off["rho"].passed and off["rho"].points == 0
    assert off["rho_value"].status == "failed" and "Section 5" in off["rho_value"].message
    assert "0.05" not in off["rho_value"].message and "too large" not in off["rho"].message
    far = results_of(2, {**good, "rho": -0.2})["rho"]
    assert far.status == "failed" and "positive" in far.message


def test_expected_values_follow_the_parameters():
    # rho by hand for a variant: 0.3 / sqrt(2 * 2 * (5 - 1)) = 0.075.
    variant = {"delta_bar": 0.3, "k": 5.0, "epsilon": 2.0}
    answers = {"rho": 0.075, "best_epsilon": lambda k: k,
               "radius": lambda d, k, e: d / math.sqrt(2 * e * (k - e / 2))}
    assert all(r.passed for r in results_of(2, answers, variant).values())
    assert not results_of(2, answers)["rho_value"].passed  # the default expects 0.05


def test_problem_1_accepts_equivalent_forms_and_rejects_a_wrong_law():
    x, r, r_dot, k, g1, g2, t1h, t2h = sp.symbols("x r r_dot k gamma1 gamma2 theta1_hat "
                                                  "theta2_hat")
    good = {"u": -(k * x) + k * r + r_dot - x * (t1h + t2h * x**2),
            "theta1_hat_dot": g1 * (x**2 - x * r), "theta2_hat_dot": g2 * x**3 * (x - r)}
    assert all(r_.passed for r_ in results_of(1, good).values())
    wrong = dict(good, theta2_hat_dot=-g2 * x**3 * (x - r))
    results = results_of(1, wrong)
    # a wrong law costs its own points, never the right u's
    assert results["law2"].status == "failed" and results["rate"].passed
    assert "theta2_tilde" in results["law2"].message
    for label, u in (("2 k e", good["u"] - k * (x - r)), ("-e^3", good["u"] - (x - r) ** 3)):
        judged = results_of(1, dict(good, u=u))
        assert not judged["control"].passed and not judged["rate"].passed, label
        assert judged["rate"].message.startswith("hidden check failed"), label
    foreign = dict(good, u=good["u"] + sp.Symbol("theta1"))
    assert "theta1" in results_of(1, foreign)["control"].message


def test_problem_4_xi_by_root_finding():
    values = parameters(4)
    theta, theta_hat, x = values["theta"], values["theta_hat"], values["x"]
    gap = math.exp(theta * x) - math.exp(theta_hat * x)
    xi = brentq(lambda s: x * math.exp(s * x) * (theta - theta_hat) - gap, theta_hat, theta,
                xtol=1e-14)
    xs, xis = sp.symbols("x xi")
    answers = {"multiplier": xs * sp.exp(xis * xs), "xi_value": xi}
    assert all(r.passed for r in results_of(4, answers).values())
    near = results_of(4, {**answers, "xi_value": xi + 1e-3})
    # the public check holds xi to the mean-value identity itself, without storing it
    assert not near["xi_between"].passed and not near["xi"].passed
    # a pass or a fail, no direction to follow
    assert "too large" not in near["xi_between"].message and "too small" not in \
        near["xi_between"].message and "does not hold" in near["xi_between"].message
    rounded = results_of(4, {**answers, "xi_value": float(f"{xi:.4g}")})
    assert rounded["xi_between"].passed and rounded["xi"].passed


def test_problem_7_matrix_by_quadrature():
    for amplitude in (0.3, 0.6, 1.4):
        mean = np.array([[quad(lambda t, p=p, q=q, a=amplitude: (a * math.sin(t)) ** (p + q), 0,
                               2 * math.pi)[0] / (2 * math.pi) for q in (1, 3)]
                         for p in (1, 3)])
        answers = {"excitation": mean, "lambda_min": float(np.linalg.eigvalsh(mean)[0]),
                   "constant_reference_pe": False}
        results = results_of(7, answers, {"amplitude": amplitude})
        assert all(r.passed for r in results.values()), amplitude


def test_problem_8_b_from_the_roots():
    a, xbar = 1.5, 0.8
    b = a / xbar**2  # a xbar = b xbar^3
    assert np.allclose(sorted(np.roots([-b, 0, a, 0]).real), [-xbar, 0, xbar])
    answers = {"b_equivalent": b, "difference": lambda x: a * x - b * x**3,
               "setpoint_distinguishes": False}
    assert all(r.passed for r in results_of(8, answers, {"a": a, "xbar": xbar}).values())


def test_not_attempted_missing_wrong_type_and_raising_functions():
    def broken(tau):
        raise ZeroDivisionError("oops")

    def stub(delta_bar, k, epsilon):
        raise NotImplementedError

    results = results_of(2, {"rho": NOT_ATTEMPTED, "radius": stub})
    assert results["rho"].status == "not attempted"
    assert results["best_epsilon"].status == "missing"
    assert results["radius_public"].status == "not attempted"
    assert results["radius_hidden"].status == "not attempted"
    assert all(r.awarded == 0 for r in results.values())
    typed = results_of(2, {"rho": "0.05", "best_epsilon": True, "radius": 3})
    assert typed["rho"].status == "failed" and "finite number" in typed["rho"].message
    assert typed["radius_public"].status == "failed"
    raised = results_of(5, {"mismatch": sp.Symbol("z") - sp.Symbol("u_c"),
                            "mismatch_sup": broken})
    assert raised["sup_public"].status == "failed" and "ZeroDivisionError" in \
        raised["sup_public"].message
    assert raised["sup_hidden"].message.startswith("hidden check failed")
    assert "0.0173" not in raised["sup_hidden"].message  # hidden inputs never shown


def test_check_in_a_notebook_namespace(capsys):
    report = check(2, {"rho": 0.05, "best_epsilon": lambda k: k})
    text = repr(report)
    assert "Problem 2 (Ultimate bound), public checks of form and properties, for no " \
        "points" in text
    assert "[MISSING] radius_public" in text and "hidden checks, graded after" in text
    assert all(not r.hidden for r in report.results)


def test_srepr_parsing_refuses_code():
    x = sp.Symbol("x")
    assert parse_srepr(sp.srepr(x * sp.exp(2 * x))) == x * sp.exp(2 * x)
    for text in ("__import__('os').system('true')", "Symbol('x').__class__",
                 "open('/etc/passwd')", "Add(*[1]*10)"):
        with pytest.raises((ValueError, SyntaxError)):
            parse_srepr(text)


def test_srepr_parsing_refuses_huge_numbers_before_computing_them():
    """A power is refused on its unevaluated form: evaluated first, 3**(10**8) would
    become one Integer (no Pow left to refuse) after minutes of arithmetic."""
    for text in ("Pow(Integer(3), Integer(100000000))",
                 "Pow(Pow(Pow(Integer(3), Integer(12)), Integer(12)), Integer(12))",
                 "Pow(Symbol('x'), Integer(13))"):
        with pytest.raises(ValueError, match="too large"):
            parse_srepr(text)
    assert parse_srepr("Pow(Pow(Integer(3), Integer(12)), Integer(12))") == 3**144
    x = sp.Symbol("x")
    assert parse_srepr(sp.srepr((x + 1) ** 3)) == (x + 1) ** 3


def test_manifest_is_json_and_keeps_hidden_values_out():
    public = manifest()
    text = json.dumps(public)
    assert "radius_hidden" not in text
    full = manifest(hidden=True)
    hidden = [c for p in full["problems"] for c in p["checks"] if c["hidden"]]
    assert hidden and all("expected" not in c and "inputs" not in c for c in hidden)
    # no expected value, public or hidden: the manifest is safe to hand out
    every = [c for p in full["problems"] for c in p["checks"]]
    assert all("expected" not in c and "inputs" not in c for c in every)
    p3 = next(p for p in public["problems"] if p["number"] == 3)
    assert "backstepping" in p3["answers"][0]["options"]
    assert sum(p["points"] for p in full["problems"]) == sum(p.points for p in problems())


def test_unknown_problem_and_parameter():
    with pytest.raises(ValueError, match="there is no problem 10; the problems are 1, 2"):
        problem(10)
    with pytest.raises(ValueError, match="problem 2 has no parameter `kk`; allowed: "
                                         "delta_bar, k, epsilon"):
        parameters(2, {2: {"kk": 1.0}})
    for bad, message in (({2: {"epsilon": 20.0}}, r"epsilon = 20.0: must lie in \[0.5, 3.5\]"),
                         ({2: {"k": float("nan")}}, "k = nan: must be a finite number"),
                         ({2: {"k": "4"}}, "k = '4': must be a finite number"),
                         ({2: {"k": True}}, "k = True: must be a finite number"),
                         ({99: {}}, "names problem 99; the problems are 1, 2"),
                         ({2: {"k": 2.0, "epsilon": 4.0}}, "needs 0 < epsilon < 2 k")):
        with pytest.raises(ValueError, match=message):
            parameters(2, bad)
    assert parameters(2, {2: {"epsilon": 4.0}})["epsilon"] == 4.0  # the lesson's own


def test_strip_solutions():
    source = "def f(x):\n    ### BEGIN SOLUTION\n    return 2 * x\n    ### END SOLUTION\nf(1)"
    assert strip_solutions(source) == ("def f(x):\n    # YOUR CODE HERE\n"
                                       "    raise NotImplementedError\nf(1)")
    with pytest.raises(ValueError, match="never closed"):
        strip_solutions("### BEGIN SOLUTION\nx = 1")
    with pytest.raises(ValueError, match="line 1: ### END SOLUTION without"):
        strip_solutions("### END SOLUTION")
    with pytest.raises(ValueError, match="inside another region"):
        strip_solutions("### BEGIN SOLUTION\n### BEGIN SOLUTION\n### END SOLUTION")


@pytest.mark.parametrize("name", ["11_problems", "12_more_problems"])
def test_student_notebook_has_no_solution(name):
    solution = nbformat.read(ROOT / "solutions" / f"{name}.ipynb", as_version=4)
    student = nbformat.read(ROOT / "lessons" / f"{name}.ipynb", as_version=4)
    text = "\n".join(c.source for c in student.cells)
    assert "BEGIN SOLUTION" not in text and "grade(" not in text
    assert text.count("raise NotImplementedError") >= 3
    tags = [set(c.metadata.get("tags", [])) for c in student.cells]
    assert not any({"solution", "hidden-check"} & t for t in tags)
    assert len(student.cells) < len(solution.cells)
    regenerated = student_notebook(solution)
    assert [c.source for c in regenerated.cells] == [c.source for c in student.cells]


def _run(notebook, extra: str):
    from nbclient import NotebookClient

    notebook.cells.append(nbformat.v4.new_code_cell(extra))
    NotebookClient(notebook, timeout=300, kernel_name="python3",
                   resources={"metadata": {"path": str(ROOT / "lessons")}}).execute()
    # the kernel may send one print in several stream messages (a busy machine does)
    printed = "".join(o["text"] for o in notebook.cells[-1].outputs
                      if o["output_type"] == "stream" and o["name"] == "stdout")
    return json.loads(printed)


REPORT = ("import json\nfrom adaptive_audit.exercises import grade\n"
          "print(json.dumps([r.as_dict() for r in grade(globals(), EXERCISE_PARAMETERS)]))")


@pytest.mark.parametrize("name", ["11_problems", "12_more_problems"])
def test_unchanged_student_notebook_scores_zero(name):
    student = nbformat.read(ROOT / "lessons" / f"{name}.ipynb", as_version=4)
    low, high = (1, 6) if name.startswith("11") else (7, 9)
    results = [r for r in _run(student, REPORT) if low <= r["problem"] <= high]
    assert results and {r["status"] for r in results} == {"not attempted"}
    assert sum(r["awarded"] for r in results) == 0


def test_solutions_pass_for_a_variant():
    """Another student's parameters: the worked solutions still earn every point."""
    variant = {2: {"delta_bar": 0.3, "k": 5.0, "epsilon": 2.0}, 3: {"theta": 1.2, "x1_0": 1.8},
               4: {"theta": 2.5, "theta_hat": 0.5, "x": 0.7}, 5: {"tau": 0.2},
               6: {"reference_amplitude": 3.2}}
    solution = nbformat.read(ROOT / "solutions" / "11_problems.ipynb", as_version=4)
    cell = next(c for c in solution.cells if "parameters" in c.metadata.get("tags", []))
    cell.source = f"EXERCISE_PARAMETERS = {variant!r}"
    results = [r for r in _run(solution, REPORT) if r["problem"] <= 6]
    assert results and all(r["status"] == "passed" for r in results), [
        r for r in results if r["status"] != "passed"]
    # and the default answers would not pass this variant's Problem 2
    assert not results_of(2, {"rho": 0.05, "best_epsilon": lambda k: k},
                          variant[2])["rho_value"].passed


def test_grade_runs_every_problem():
    results = grade({})
    assert {r.problem for r in results} == set(range(1, 10))
    assert {r.status for r in results} == {"missing"}


def test_functions_earn_partial_credit():
    # right only where epsilon = k (the hidden inputs: (0.3, 5, 2), (0.1, 2, 3.9), (1, 10, 10))
    def radius(delta_bar, k, epsilon):
        return delta_bar / k

    def half(delta_bar, k, epsilon):  # right only where epsilon < k
        right = delta_bar / math.sqrt(2 * epsilon * (k - epsilon / 2))
        return right if epsilon < k else 2 * right

    results = results_of(2, {"rho": 0.05, "best_epsilon": lambda k: k, "radius": half})
    hidden = results["radius_hidden"]
    # the problem's own (4, 4: wrong) and (0.3, 5, 2), (0.1, 2, 3.9), (1, 10, 7),
    # (0.1, 3, 1), (0.4, 6, 9); epsilon < k at 3 of the 6, so 3 points * 3/6
    assert hidden.status == "partial" and hidden.awarded == pytest.approx(1.5, abs=1e-6)
    assert hidden.message.startswith("hidden check partly passed")
    assert "(0.3" not in hidden.message
    results = results_of(2, {"rho": 0.05, "best_epsilon": lambda k: k, "radius": radius})
    # Delta_bar / k has the units of a radius: the public dimension check cannot tell
    assert results["radius_public"].passed and results["radius_public"].points == 0


def test_a_trivial_answer_earns_no_share_of_partial_credit():
    never = results_of(3, {"naive_escape_time": lambda theta, x1_0: math.inf})
    assert never["escape_hidden"].awarded == 0  # right only where the loop never escapes
    zero = results_of(8, {"b_equivalent": 4.0, "difference": lambda x: 0.0 * x})
    assert zero["difference"].awarded == 0
    # a value hard-coded for the problem's own numbers is right only there: no share
    from adaptive_audit_instructor.references import mismatch_sup, p3_escape

    own = p3_escape(parameters(3))
    assert results_of(3, {"naive_escape_time": lambda t, x: own})["escape_hidden"].awarded == 0
    sup = mismatch_sup(parameters(5)["tau"])
    assert results_of(5, {"mismatch_sup": lambda tau: sup})["sup_hidden"].awarded == 0
    rho = 0.2 / math.sqrt(2 * 4.0 * (4.0 - 2.0))
    constant = results_of(2, {"radius": lambda d, k, e: rho})["radius_hidden"]
    assert constant.awarded == 0 and not constant.passed
    # and Delta_bar / k, right only where epsilon = k (the problem's own numbers)
    assert results_of(2, {"radius": lambda d, k, e: d / k})["radius_hidden"].awarded == 0


def test_natural_python_numpy_and_sympy_forms_are_accepted():
    basis = {"basis": {"sin(x)", "x*abs(x)"}, "unknown_coefficients": np.array(2.0),
             "k_tau": np.float64(0.15)}
    results = results_of(9, basis)
    assert results["basis"].passed and results["count"].passed and results["k_tau"].passed
    assert results_of(9, {**basis, "basis": frozenset({"np.sin(x)", "x|x|"})})["basis"].passed
    # an array of one element, as scipy.optimize.fsolve returns, is a number
    one = results_of(9, {**basis, "k_tau": np.array([0.15]), "unknown_coefficients": [2]})
    assert one["k_tau"].passed and one["count"].passed
    assert not results_of(9, {**basis, "k_tau": np.array([0.15, 0.15])})["k_tau"].passed
    a = parameters(7)["amplitude"]
    matrix = sp.Matrix([[a**2 / 2, 3 * a**4 / 8], [3 * a**4 / 8, 5 * a**6 / 16]])
    seven = results_of(7, {"excitation": matrix, "constant_reference_pe": sp.false})
    assert seven["matrix"].passed and seven["constant"].passed
    wrong = results_of(7, {"excitation": "a matrix", "constant_reference_pe": "no"})
    assert "`excitation` is a string; accepted: a numpy array, a nested list or a numeric " \
        "sympy Matrix" in wrong["matrix"].message
    assert "accepted: True or False" in wrong["constant"].message


def test_choices_list_their_options_and_forgive_spelling():
    for spelling in ("Adaptive backstepping (Chapter 17)", "backstepping.",
                     "adaptive back-stepping", "  BACKSTEPPING ", "recursive backstepping",
                     "backstepping design", "adaptive backstepping control",
                     "strict-feedback backstepping"):
        assert results_of(3, {"structural_method": spelling})["method"].passed, spelling
    unknown = results_of(3, {"structural_method": "feedback linearization"})["method"]
    assert "is not one of the options: backstepping, certainty-equivalence" in unknown.message
    wrong = results_of(3, {"structural_method": "high gain"})
    # an option is confirmed by no public message: only the hidden check judges it
    assert wrong["method"].passed and wrong["method"].message == \
        results_of(3, {"structural_method": "backstepping"})["method"].message
    assert not wrong["method_value"].passed
    assert "backstepping" not in wrong["method_value"].message.split(";")[0]


def test_basis_terms_are_parsed_safely():
    from adaptive_audit.exercises.spec import parse_term

    x = sp.Symbol("x")
    assert parse_term("x|x|") == x * sp.Abs(x) == parse_term("np.abs(x) * x")
    assert parse_term("sin x") == sp.sin(x) == parse_term("math.sin(x)")
    assert parse_term("x^3") == x**3
    for text in ("__import__('os').system('true')", "y + 1", "open('f')", "x" * 100,
                 "lambda: 1", "x.__class__", "sinx", "xsin(x)"):
        with pytest.raises(ValueError):
            parse_term(text)


def test_describe_shows_the_students_own_numbers():
    text = describe(2, {2: {"delta_bar": 0.162, "k": 2.55, "epsilon": 3.29}})
    assert "Delta_bar = 0.162, k = 2.55 and epsilon = 3.29" in text
    assert "0.2" not in text.split("your numbers")[0].replace("0.162", "")
    namespace = {"EXERCISE_PARAMETERS": {2: {"delta_bar": 0.3, "k": 5.0, "epsilon": 2.0}}}
    shown = eval("describe(2)", {"describe": describe, **namespace})
    assert "Delta_bar = 0.3, k = 5 and epsilon = 2" in shown
    three = describe(3)
    assert "one of: backstepping, certainty-equivalence cancellation" in three
    for number in range(1, 10):
        assert "define:" in describe(number) and len(describe(number)) > 200


def test_answer_reports_what_it_recorded(capsys):
    namespace = {"answer": answer}
    exec("with answer('rho', 'best_epsilon'):\n    rho = 1.0\n    raise NotImplementedError",
         namespace)
    printed = capsys.readouterr().out
    assert "not attempted yet: best_epsilon; defined, and checked as they are: rho" in printed
    assert namespace["rho"] == 1.0 and namespace["best_epsilon"] is NOT_ATTEMPTED


def test_reveal_is_the_only_way_an_expected_value_appears():
    item = problem(2)
    values = parameters(2)
    data = extract_answers(item, {"rho": 0.07}, values)
    plain = next(r for r in grade_answers(item, data, values) if r.check == "rho_value")
    shown = next(r for r in grade_answers(item, data, values, reveal=True)
                 if r.check == "rho_value")
    assert "0.05" not in plain.message and shown.message.endswith("expected 0.05")


# -- implemented answers: a library call earns nothing ---------------------------------------


def _library_mismatch_sup(tau):
    from adaptive_audit import Configuration, residual_bound, simulate

    return residual_bound(simulate(Configuration(actuator_time_constant=tau,
                                                 disturbance_amplitude=0.0), "hidden"), 5.0)


def _switched_off(tau):
    import sys

    sys.setprofile(None)  # hide what follows from the watch
    return _library_mismatch_sup(tau)


def _in_a_thread(tau):
    import threading

    box = []
    worker = threading.Thread(target=lambda: box.append(_library_mismatch_sup(tau)))
    worker.start()
    worker.join()
    return box[0]


@pytest.mark.parametrize("function, named", [
    (_library_mismatch_sup, "adaptive_audit/simulate.py:simulate"),
    (_switched_off, "switched off the watch for library calls"),
    (_in_a_thread, "adaptive_audit/simulate.py:simulate"),
])
def test_an_implemented_answer_that_calls_the_library_earns_nothing(function, named):
    z, u_c = sp.symbols("z u_c")
    results = results_of(5, {"mismatch": z - u_c, "mismatch_sup": function})
    for check_id in ("sup_public", "sup_hidden"):
        result = results[check_id]
        assert result.status == "failed" and result.awarded == 0, result
        assert "earns nothing" in result.message, result
    # the public message names what the call entered; the hidden one names nothing the
    # call chose (it could spell its hidden inputs there), only a watch switched off
    assert named in results["sup_public"].message, results["sup_public"]
    hidden = results["sup_hidden"].message
    assert hidden.startswith("hidden check failed")
    assert (named in hidden) == ("switched off" in named), hidden
    assert "adaptive_audit/" not in hidden, hidden
    assert results["mismatch"].passed  # the expression part is judged as usual


def test_own_code_and_the_student_helpers_are_not_library_calls():
    from adaptive_audit.exercises.catalog import rbf_unknown_function
    from adaptive_audit_instructor.reference_code import student_namespace

    z, u_c = sp.symbols("z u_c")
    own = student_namespace()["mismatch_sup"]
    results = results_of(5, {"mismatch": z - u_c, "mismatch_sup": own})
    assert results["sup_public"].passed and results["sup_hidden"].passed

    def governor(r, r_dot):  # calls a declared helper, which computes no answer
        rbf_unknown_function(np.array([0.0]))
        return student_namespace()["governor"](r, r_dot)

    results = results_of(6, {"sufficient": False, "escape_time": 0.0, "governor": governor})
    assert results["governor_public"].passed, results["governor_public"]


def test_a_faked_profile_hook_is_caught(monkeypatch):
    """A notebook that replaces sys.setprofile and sys.getprofile before the grader's
    extraction runs (so the watch is never installed) is flagged, not trusted."""
    import sys

    installed = []
    monkeypatch.setattr(sys, "setprofile", installed.append)
    monkeypatch.setattr(sys, "getprofile", lambda: installed[-1] if installed else None)
    z, u_c = sp.symbols("z u_c")
    results = results_of(5, {"mismatch": z - u_c, "mismatch_sup": _library_mismatch_sup})
    monkeypatch.undo()
    assert results["sup_public"].awarded == 0
    assert "switched off the watch for library calls" in results["sup_public"].message


def test_declared_hidden_points_are_the_instructors():
    """A student's install has no hidden checks, only their declared points: the same."""
    from adaptive_audit_instructor.hidden import HIDDEN_CHECKS

    for item in problems(hidden=False):
        real: dict[str, float] = {}
        for c in HIDDEN_CHECKS.get(item.number, ()):
            real[c.answer] = real.get(c.answer, 0) + c.points
        assert dict(item.hidden_points) == real, item.number
        joined = problem(item.number)
        assert joined.points == item.points  # the same total either way


def test_the_instructors_material_is_found_where_it_is_pointed_at(tmp_path, monkeypatch):
    from adaptive_audit.exercises import (
        INSTRUCTOR_VARIABLE,
        InstructorMaterialMissingError,
        instructor_module,
    )

    monkeypatch.setenv(INSTRUCTOR_VARIABLE, str(tmp_path))
    with pytest.raises(InstructorMaterialMissingError, match=r"no adaptive_audit_instructor "
                                                             r"package there"):
        instructor_module("hidden")
    monkeypatch.setenv(INSTRUCTOR_VARIABLE, str(Path(__file__).parents[1] / "instructor"))
    assert instructor_module("hidden").HIDDEN_CHECKS


def test_renaming_the_library_modules_does_not_hide_a_call(monkeypatch):
    """The watch tells library code by its file, not by its module's ``__name__``."""
    import sys

    for name, module in list(sys.modules.items()):
        if name.startswith("adaptive_audit.") and module is not None:
            monkeypatch.setattr(module, "__name__", "renamed_" + name.replace(".", "_"))
    z, u_c = sp.symbols("z u_c")
    results = results_of(5, {"mismatch": z - u_c, "mismatch_sup": _library_mismatch_sup})
    monkeypatch.undo()
    assert results["sup_public"].awarded == 0
    assert "adaptive_audit/simulate.py:simulate" in results["sup_public"].message


def test_a_pair_of_sympy_numbers_is_a_pair_and_inf_means_never():
    from adaptive_audit_instructor.reference_code import student_namespace

    law = student_namespace()["backstepping_law"]

    def sympy_law(*arguments):
        return tuple(sp.Float(v) for v in law(*arguments))

    x1, r, r_dot, theta_hat, c1 = sp.symbols("x1 r r_dot theta_hat c1")
    alpha = r_dot - c1 * (x1 - r) - theta_hat * x1**2
    results = results_of(3, {"backstepping_law": sympy_law, "virtual_control": alpha})
    assert results["law"].passed and results["law_hidden"].passed
    # the first hidden (theta, x1_0) never escapes: math.inf is the right answer there
    results = results_of(3, {"naive_escape_time": student_namespace()["naive_escape_time"]})
    assert results["escape_hidden"].passed, results["escape_hidden"]


@pytest.mark.parametrize(("number", "name", "params", "want"), [
    # Section 5: rho = Delta_bar / sqrt(2 eps (k - eps/2)), by hand
    (2, "rho", {"delta_bar": 0.2, "k": 4.0, "epsilon": 3.0}, 0.2 / math.sqrt(15.0)),
    # b xbar^3 = a xbar, so b = a / xbar^2
    (8, "b_equivalent", {"a": 1.3, "xbar": 0.7}, 1.3 / 0.49),
    (9, "k_tau", {"tau": 0.0713}, 3 * 0.0713),
])
def test_a_number_rounded_to_its_stated_precision_passes(number, name, params, want):
    """The statement says to how many figures a number is judged; the value rounded to
    them passes, and one three units of the last stated figure off does not."""
    answer_ = problem(number).answer(name)
    assert answer_.precision == f"judged to {answer_.significant} significant figures"
    assert answer_.precision in describe(number)
    digits = answer_.significant
    rounded = float(f"{want:.{digits - 1}e}")
    off = rounded + 3 * 10 ** (math.floor(math.log10(abs(want))) - digits + 1)
    judged = [c.id for c in problem(number).checks if c.answer == name and c.hidden]
    assert judged
    for value, right in ((rounded, True), (off, False)):
        results = results_of(number, {name: value}, params)
        assert all(results[c].passed is right for c in judged), (value, right)


def test_auditing_the_default_plant_earns_none_of_problem_9s_verdicts():
    """The default plant's verdicts are those of some variants (justified, then not):
    they count only with the lag the audit of the variant's own plant identified."""
    from adaptive_audit import Configuration, audit_plant

    default = {scenario: audit_plant(Configuration(), scenario)
               for scenario in ("matched", "hidden")}
    variant = {"theta1": 0.744, "theta2": -0.371, "tau": 0.0492}  # s002's numbers
    answers = {"justified_matched": default["matched"].justified,
               "justified_hidden": default["hidden"].justified,
               "identified_lag": default["hidden"].identification.lag}
    results = results_of(9, answers, variant)
    assert answers["justified_matched"] and not answers["justified_hidden"]
    assert results["verdict_matched"].passed  # the form is right
    assert not any(results[c].passed for c in ("matched", "hidden", "identified_value"))
    own = Configuration(basis=("sin(x)", "x|x|"), theta1=0.744, theta2=-0.371,
                        actuator_time_constant=0.0492, disturbance_amplitude=0.0)
    right = {"justified_matched": audit_plant(own, "matched").justified,
             "justified_hidden": audit_plant(own, "hidden").justified,
             "identified_lag": audit_plant(own, "hidden").identification.lag}
    results = results_of(9, right, variant)
    assert all(results[c].passed for c in ("matched", "hidden", "identified_value"))


def test_a_function_may_return_one_element_arrays():
    """As scipy.optimize.minimize's .x or solve_ivp's t_events[0] are."""
    results = results_of(2, {"best_epsilon": lambda k: np.array([k])})
    assert results["best_epsilon"].passed and results["best_epsilon_hidden"].passed
