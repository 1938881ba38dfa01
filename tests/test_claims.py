"""Claims: a false statement stops the notebook; prose numbers come from the outputs."""

from __future__ import annotations

import re
from pathlib import Path

import nbformat
import pytest

from adaptive_audit.claims import Claim, ClaimError, claim, ledger, reset, summary

ROOT = Path(__file__).resolve().parent.parent

#: Lesson notebooks whose prose has been brought under claims (issue: teaching truth);
#: the others follow, and join this list as they do.
CLAIMED = ("01_parametric_vs_structural", "02_exact_lyapunov_cancellation",
           "03_residuals_and_ultimate_bounds", "04_failure_modes", "05_nonlinear_parameterization",
           "06_indistinguishability", "07_function_approximation", "08_structural_audit",
           "09_case_study", "10_four_language_comparison")


def test_a_claim_that_holds_is_printed_with_its_values(capsys):
    reset()
    assert claim("the hidden plant tracks worse", 0.045 > 0.039, hidden=0.045067,
                 matched=0.038922) is None
    assert "claim holds: the hidden plant tracks worse  [hidden = 0.04507, matched = 0.03892]" \
        in capsys.readouterr().out
    assert ledger() == (Claim("the hidden plant tracks worse",
                              {"hidden": 0.045067, "matched": 0.038922}),)
    assert summary() == "1 claim(s) in this notebook, all holding"


def test_a_claim_prints_every_value_to_four_digits_whatever_its_container(capsys):
    """Tuples, lists, numpy arrays and numpy scalars alike: no full-precision repr (whose
    last digits depend on the CPU) reaches a stored output."""
    import numpy as np

    reset()
    claim("theta is recovered", True, theta=(np.float64(0.7999999935567127), -0.40000000499),
          grid=np.array([0.123456789, 2.0]), rms=np.float64(0.0389221438), count=3,
          points=np.int64(20001), held=np.bool_(True), by_plant={"hidden": 0.0450671234})
    assert capsys.readouterr().out == (
        "claim holds: theta is recovered  [theta = (0.8, -0.4), grid = (0.1235, 2), "
        "rms = 0.03892, count = 3, points = 20001, held = True, by_plant = {hidden: 0.04507}]\n")


def test_a_false_claim_raises_with_the_statement_and_values():
    reset()
    with pytest.raises(ClaimError, match=r"claim does not hold: the error falls  \[rms = 0.3\]"):
        claim("the error falls", False, rms=0.3)
    assert ledger() == ()


def test_a_planted_false_claim_fails_the_notebook(tmp_path):
    """What nbval and ``make notebooks`` see when a sentence stops being true."""
    from nbclient import NotebookClient
    from nbclient.exceptions import CellExecutionError

    notebook = nbformat.v4.new_notebook(cells=[
        nbformat.v4.new_markdown_cell("The error falls by a third."),
        nbformat.v4.new_code_cell("from adaptive_audit.claims import claim\n"
                                  "before, after = 1.389, 1.009\n"
                                  "claim('the error falls by a third', "
                                  "abs(1 - after / before - 1 / 3) < 0.02, "
                                  "before=before, after=after)")])
    client = NotebookClient(notebook, timeout=120, kernel_name="python3",
                            resources={"metadata": {"path": str(tmp_path)}})
    with pytest.raises(CellExecutionError) as raised:
        client.execute()
    assert "ClaimError" in str(raised.value)
    assert "claim does not hold: the error falls by a third  [before = 1.389, after = 1.009]" \
        in str(raised.value)


_NUMBER = re.compile(r"(?<![\w.$\\^_{])(\d+\.\d+)(?![\w.])")


def _prose_numbers(source: str) -> set[str]:
    """Decimal numbers in a markdown cell's prose (math between $...$ left out)."""
    text = re.sub(r"\$\$.*?\$\$|\$[^$]*\$", " ", source, flags=re.S)
    text = re.sub(r"`[^`]*`", " ", text)
    return set(_NUMBER.findall(text))


def _outputs(notebook: nbformat.NotebookNode) -> str:
    parts = []
    for cell in notebook.cells:
        if cell.cell_type == "code":
            parts.append(cell.source)  # a configured input (tau = 0.05) counts as shown
            for output in cell.get("outputs", []):
                parts.append(str(output.get("text", "")))
                parts.append(str(output.get("data", {}).get("text/plain", "")))
    return "\n".join(parts)


#: A number as an output prints it: decimals, with an exponent or not, never a piece of
#: a longer number (so 11.53 does not show 1.5).
_SHOWN_NUMBER = re.compile(r"(?<![\w.])\d+\.\d+(?:e[-+]?\d+)?(?![\w.])", re.I)


def _backs(prose: str, shown: str) -> bool:
    """Whether some number in ``shown`` is ``prose`` to the prose's decimals.

    ``0.0843`` backs "0.084", ``0.0500`` backs "0.05", ``1.10e-02`` backs "0.011";
    ``11.53`` does not back "1.5", and neither does ``0.0307`` back "0.0308".
    """
    decimals = len(prose.split(".")[1])
    target = float(prose)
    return any(round(float(text), decimals) == target
               for text in _SHOWN_NUMBER.findall(shown))


@pytest.mark.parametrize("name", CLAIMED)
def test_every_prose_number_is_backed_by_an_output(name):
    notebook = nbformat.read(ROOT / "lessons" / f"{name}.ipynb", as_version=4)
    shown = _outputs(notebook)
    missing = sorted(n for cell in notebook.cells if cell.cell_type == "markdown"
                     for n in _prose_numbers(cell.source) if not _backs(n, shown))
    assert not missing, f"{name}: prose numbers no output backs: {missing}"


@pytest.mark.parametrize("name", CLAIMED)
def test_the_notebook_ends_with_its_claims_summary(name):
    notebook = nbformat.read(ROOT / "lessons" / f"{name}.ipynb", as_version=4)
    last = [c for c in notebook.cells if c.cell_type == "code"][-1]
    text = "".join(o.get("text", "") for o in last.outputs)
    match = re.search(r"(\d+) claim\(s\) in this notebook, all holding", text)
    assert match and int(match.group(1)) >= 1, text


def test_the_prose_number_check_catches_a_hand_typed_number():
    notebook = nbformat.v4.new_notebook(cells=[
        nbformat.v4.new_markdown_cell("The error is 0.0308 at $k = 2.5$."),
        nbformat.v4.new_code_cell("print(0.0307)")])
    notebook.cells[1].outputs = [nbformat.v4.new_output("stream", text="0.0307\n")]
    shown = _outputs(notebook)
    assert _prose_numbers(notebook.cells[0].source) == {"0.0308"}
    assert not _backs("0.0308", shown)


@pytest.mark.parametrize(("prose", "shown", "backed"), [
    ("0.084", "eps_bar = 0.0843", True),  # rounded to the prose's decimals
    ("0.05", "rho = 0.0500", True),
    ("0.011", "calibrated 1.10e-02", True),
    ("1.5", "margin 1.5,", True),
    ("1.5", "error 11.53 and 21.5", False),  # a piece of a longer number is not it
    ("1.5", "version 1.5.2", False),
    ("0.36", "k tau = 0.364", True),
    ("0.36", "k tau = 0.366", False),
    ("0.0308", "0.0307", False),
])
def test_a_prose_number_is_backed_only_by_an_output_that_rounds_to_it(prose, shown, backed):
    assert _backs(prose, shown) is backed
