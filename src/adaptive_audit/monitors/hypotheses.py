"""Which structure explains the residual: competing hypotheses on online data (Section 10).

A residual the model class does not explain has one of three kinds of cause, and
the audit must say which, because each asks for another remedy:

* an **input-channel lag** (Section 11's hidden actuator; assumption 1): the
  residual is ``-tau u_c'`` with ``tau >= 0``;
* a **state-dependent term outside the basis** (assumption 5): the residual is a
  function ``c psi(x)`` of the state;
* an **exogenous input** (Section 6's ``Delta``: a disturbance, sensor noise): the
  residual is a function of time that no function of ``x`` reproduces.

:func:`compare_hypotheses` fits the plant's equation in filtered form (the
state-variable filter ``F(s) = lambda^2/(s + lambda)^2`` of
:mod:`.identification`, instruments made from the reference only)

    F (x' - u_c) = theta^T F phi(x) + sum_j beta_j F h_j + F w,              (H)

where each hypothesis adds its own columns ``h_j``: ``-u_c'`` for a lag, a
candidate ``psi(x)`` from a dictionary of even and odd shapes for a term outside
the basis (:data:`~adaptive_audit.models.BASIS_FUNCTIONS` less the basis), a
sinusoid ``sin, cos (nu t)`` at a frequency found in the residual's spectrum for an
exogenous input.  Hypotheses are compared by **cross-validation over whole
reference periods**: each period in turn is predicted by the fit to the others
(Ljung, 1999, Sec. 16.5; Soderstrom and Stoica, 1989, Sec. 11.3).  A shape picked
out of a dictionary because it happens to fit one stretch of data does not predict
another, so the choice among the dictionary's terms is paid for by the held-out
error, not by a significance level that would have to be corrected for the number
of terms tried.

Forward selection: starting from the basis, the candidate that most lowers the
held-out RMS is added while it lowers it by at least :data:`IMPROVEMENT`, until
the held-out RMS is below the material level (the calibrated threshold).  Among
candidates whose held-out RMS lies within :data:`PARSIMONY` of the best, a
one-column structural explanation (a lag, a term in ``x``) is preferred to a
sinusoid pair, and a sinusoid pair to the six columns of a free periodic input.

What online data cannot separate (Section 8)
--------------------------------------------
Under a one-frequency reference the loop's signals are periodic in steady state.
An exogenous input at a harmonic of the reference is then a periodic function of
time like every function of ``x``, and a lag's ``-tau u_c'`` is one too.  The
comparison separates them only through their shapes across harmonics (a lag
scales every harmonic of ``u_c'``, a sinusoid at ``omega`` only one).  Where a free
periodic input explains the residual markedly better than any structure, the
result says "periodic, not separable" rather than guessing.  An input at the
reference's frequency in phase with ``x`` is absorbed into ``theta`` and leaves no
residual at all: no test on this data can see it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from adaptive_audit.models import BASIS_FUNCTIONS, regressor
from adaptive_audit.monitors.identification import (
    FILTER_BANDWIDTH,
    SETTLING_TIME,
    causal_filter,
    monitor_window,
)
from adaptive_audit.simulate import Trajectory

__all__ = ["PERIODS", "CONSTANT_REFERENCE_WINDOW", "comparison_window", "IMPROVEMENT",
           "PARSIMONY", "HARMONICS", "Candidate", "HypothesisComparison", "compare_hypotheses"]

#: Reference periods the comparison's window spans, one cross-validation fold each.
#: Over one period an input at a nearby frequency is nearly a function of the
#: reference and reads as a lag; over several it decorrelates.
PERIODS = 4

#: The window [s] under a constant reference (no period to count).
CONSTANT_REFERENCE_WINDOW = 40.0

#: A candidate is added only if it lowers the held-out RMS by this fraction.
IMPROVEMENT = 0.1

#: Candidates within this factor of the best held-out RMS count as equally good;
#: the simplest of them is chosen.
PARSIMONY = 1.25

#: Harmonics of the reference (0 to this) that a function of ``x`` fills in steady
#: state; spectral peaks near them are not searched for an exogenous sinusoid.
HARMONICS = 3

#: Sample spacing the comparison works at [s]: the filtered signals have no content
#: above ``lambda`` = 10 rad/s worth resolving finer.
_STEP = 0.01


@dataclass(frozen=True)
class Candidate:
    """One hypothesis term and what it did when added.

    Attributes
    ----------
    kind : {"lag", "term", "sinusoid", "periodic"}
    label : str
        ``"-tau u_c'"``, the dictionary term (``"x^2"``), ``"sin/cos(1.31 t)"`` or
        ``"harmonics 1-3 of omega"``.
    held_out : float
        Held-out RMS [x/s] of the model with this term added.
    coefficients : tuple of float
        Its fitted coefficients over the whole window (``tau_hat`` [s] for a lag).
    frequency : float
        The sinusoid's frequency [rad/s] (NaN for other kinds).
    """

    kind: str
    label: str
    held_out: float
    coefficients: tuple[float, ...]
    frequency: float = math.nan


@dataclass(frozen=True)
class HypothesisComparison:
    """The outcome of :func:`compare_hypotheses` over one window.

    Attributes
    ----------
    start, end : float
        The window [s], ``folds`` reference periods long (equal blocks under a
        constant reference).
    folds : int
    basis_held_out : float
        Held-out RMS of the basis alone [x/s].
    selected : tuple of Candidate
        The terms forward selection added, in order.
    held_out : float
        Held-out RMS of the final model [x/s].
    tried : tuple of Candidate
        Every candidate of the first step, best first (the evidence a reader checks).
    negative_lag : float
        ``tau_hat`` [s] when a lag fits only with ``tau < 0`` (physically impossible:
        the candidate is rejected), else NaN.
    lag_fit : float
        ``tau_hat`` [s] of the basis-and-lag fit over the whole window, whether or
        not the residual is material (what a plant without a lag reads).
    lag_held_out : float
        Held-out RMS [x/s] of the final model with the lag added (NaN when
        ``lag_fit <= 0``): a lag that lowers ``held_out`` by :data:`IMPROVEMENT` is
        real even where the residual is below the material level.
    excitation : float
        Smallest eigenvalue of the normalised correlation matrix of the instrumented
        basis columns (0 to 1).
    lag_excitation : float
        The same with the lag column added: how well a lag can be told from the basis.
    weakest_direction : tuple of float
        The unit vector over the basis with the smallest eigenvalue.
    lag_weakest_direction : tuple of float
        The same over the basis, then the lag.
    theta : tuple of float
        The basis coefficients of the final model over the whole window.
    """

    start: float
    end: float
    folds: int
    basis_held_out: float
    selected: tuple[Candidate, ...]
    held_out: float
    tried: tuple[Candidate, ...]
    negative_lag: float
    lag_fit: float
    lag_held_out: float
    excitation: float
    lag_excitation: float
    weakest_direction: tuple[float, ...]
    lag_weakest_direction: tuple[float, ...]
    theta: tuple[float, ...]

    def found(self, kind: str) -> Candidate | None:
        """The selected candidate of ``kind``, or None."""
        return next((c for c in self.selected if c.kind == kind), None)


def comparison_window(config) -> float:
    """The comparison's window [s]: :data:`PERIODS` reference periods, or
    :data:`CONSTANT_REFERENCE_WINDOW` under a constant reference."""
    omega = config.reference_frequency
    return PERIODS * 2 * math.pi / omega if omega > 0 else CONSTANT_REFERENCE_WINDOW


def _fit(columns: np.ndarray, instruments: np.ndarray, target: np.ndarray) -> np.ndarray:
    """Two-stage least squares: project the columns on the instruments, then fit."""
    projected = instruments @ np.linalg.lstsq(instruments, columns, rcond=None)[0]
    return np.linalg.lstsq(projected, target, rcond=None)[0]


def _held_out(columns: np.ndarray, instruments: np.ndarray, target: np.ndarray,
              folds: np.ndarray, count: int) -> float:
    """RMS of each fold's target predicted by the fit to the other folds."""
    total = 0.0
    for fold in range(count):
        train = folds != fold
        beta = _fit(columns[train], instruments[train], target[train])
        miss = target[~train] - columns[~train] @ beta
        total += float(miss @ miss)
    return math.sqrt(total / len(target))


def _excitation(columns: np.ndarray, instruments: np.ndarray) -> tuple[float, np.ndarray]:
    projected = instruments @ np.linalg.lstsq(instruments, columns, rcond=None)[0]
    scale = np.sqrt(np.mean(projected**2, axis=0))
    if not np.all(scale > 0):
        vector = (scale <= 0).astype(float)
        return 0.0, vector / np.linalg.norm(vector)
    normal = projected / scale
    values, vectors = np.linalg.eigh(normal.T @ normal / len(normal))
    vector = vectors[:, 0] * (1 if vectors[np.argmax(np.abs(vectors[:, 0])), 0] > 0 else -1)
    return max(float(values[0]), 0.0), vector


def compare_hypotheses(run: Trajectory, *, material: float,
                       settling: float = SETTLING_TIME,
                       bandwidth: float = FILTER_BANDWIDTH) -> HypothesisComparison:
    """Compare the lag, state-term and exogenous hypotheses on ``run``'s online signals.

    Uses the measured state ``x + n``, the command ``u_c`` and the reference ``r``
    only; nothing the plant hides.

    Parameters
    ----------
    run : Trajectory
        At least ``settling`` plus :func:`comparison_window` long.
    material : float
        Held-out RMS [x/s] below which the residual is immaterial and selection
        stops (the calibrated threshold).
    settling, bandwidth : float
        Earliest start of the window [s]; ``lambda`` of the filter [rad/s].

    Returns
    -------
    HypothesisComparison
    """
    cfg = run.config
    start, end = monitor_window(cfg, end=float(run.time[-1]), settling=settling,
                                window=comparison_window(cfg))
    count = PERIODS
    dt = float(run.time[1] - run.time[0])
    lam = float(bandwidth)
    low = ([lam**2], [1.0, 2 * lam, lam**2])
    slope = ([lam**2, 0.0], [1.0, 2 * lam, lam**2])

    def smooth(values: np.ndarray) -> np.ndarray:
        return causal_filter(values, dt, *low)

    def rate(values: np.ndarray) -> np.ndarray:
        return causal_filter(values - values[0], dt, *slope)

    measured = run.measured_x
    command = run.commanded_input
    reference = run.reference
    stride = max(1, round(_STEP / dt))
    inside = np.flatnonzero(run.time >= start - 1e-9)[::stride]
    time = run.time[inside]

    def cut(values: np.ndarray) -> np.ndarray:
        return values[inside]

    target = cut(rate(measured) - smooth(command))
    basis_columns = [cut(smooth(p)) for p in regressor(cfg.basis, measured)]
    basis_instruments = []
    for p in regressor(cfg.basis, reference):
        basis_instruments += [cut(smooth(p)), cut(rate(p))]
    base_g = np.stack(basis_columns, axis=1)
    base_z = np.stack(basis_instruments, axis=1)
    folds = np.minimum(((time - start) / ((end - start) / count)).astype(int), count - 1)

    first_order = cut(-rate(command))[:, None]
    first_tau = float(_fit(np.hstack([base_g, first_order]), base_z, target)[-1])
    lag_column, lag_fit = first_order, first_tau
    # the lag exactly, z - u_c = -tau s/(tau s + 1) u_c, with tau found by fixed-point
    # iteration from the first-order estimate: the first-order column -tau u_c'
    # underestimates tau by O((omega tau)^2), which at k tau ~ 1 reads as a residual
    for _iteration in range(6):
        if not lag_fit > 0:
            break
        denominator = np.polymul([1.0, 2 * lam, lam**2], [lag_fit, 1.0])
        column = cut(-causal_filter(command - command[0], dt, [lam**2, 0.0],
                                    denominator))[:, None]
        previous, lag_fit = lag_fit, float(_fit(np.hstack([base_g, column]), base_z,
                                                target)[-1])
        lag_column = column
        if abs(lag_fit - previous) <= 1e-4 * previous:
            break
    if not lag_fit > 0:
        lag_column, lag_fit = first_order, first_tau
    term_names = [name for name in BASIS_FUNCTIONS if name not in cfg.basis]
    term_columns = {name: cut(smooth(BASIS_FUNCTIONS[name](np, measured)))[:, None]
                    for name in term_names}
    term_instruments = {}
    for name in term_names:
        psi_r = BASIS_FUNCTIONS[name](np, reference)
        term_instruments[name] = np.stack([cut(smooth(psi_r)), cut(rate(psi_r))], axis=1)
    omega = cfg.reference_frequency

    def sinusoid_columns(frequency: float) -> np.ndarray:
        return np.stack([cut(smooth(np.sin(frequency * run.time))),
                         cut(smooth(np.cos(frequency * run.time)))], axis=1)

    periodic_g = np.hstack([sinusoid_columns(m * omega) for m in range(1, HARMONICS + 1)]) \
        if omega > 0 else np.zeros((len(time), 0))

    def peak_frequency(residual: np.ndarray) -> float | None:
        """The residual's strongest frequency off the reference's low harmonics."""
        step = float(time[1] - time[0])
        spectrum = np.abs(np.fft.rfft((residual - residual.mean()) * np.hanning(len(residual))))
        freqs = 2 * np.pi * np.fft.rfftfreq(len(residual), step)
        resolution = 2 * np.pi / (time[-1] - time[0])
        allowed = (freqs > 1.5 * resolution) & (freqs < lam * 2)
        if omega > 0:
            for m in range(0, HARMONICS + 1):
                allowed &= np.abs(freqs - m * omega) > 1.5 * resolution
        if not allowed.any():
            return None
        index = int(np.argmax(np.where(allowed, spectrum, -1.0)))
        # refine inside the bin by the residual power a fitted pair removes
        best, best_left = freqs[index], math.inf
        for nu in np.linspace(freqs[index] - resolution, freqs[index] + resolution, 41):
            if nu <= 0:
                continue
            pair = np.stack([np.sin(nu * time), np.cos(nu * time)], axis=1)
            left = residual - pair @ np.linalg.lstsq(pair, residual, rcond=None)[0]
            power = float(left @ left)
            if power < best_left:
                best, best_left = float(nu), power
        return best

    excitation, weakest = _excitation(base_g, base_z)
    lag_excitation, weakest_lag = _excitation(np.hstack([base_g, lag_column]), base_z)

    chosen_g, chosen_z = base_g, base_z
    basis_held = _held_out(chosen_g, chosen_z, target, folds, count)
    held = basis_held
    selected: list[Candidate] = []
    tried: tuple[Candidate, ...] = ()
    negative_lag = math.nan
    order = {"lag": 0, "term": 0, "sinusoid": 1, "periodic": 2}
    for _step in range(3):
        if held <= material:
            break
        beta = _fit(chosen_g, chosen_z, target)
        residual = target - chosen_g @ beta
        options: list[tuple[Candidate, np.ndarray, np.ndarray]] = []
        kinds = {c.kind for c in selected}
        if "lag" not in kinds:
            g = np.hstack([chosen_g, lag_column])
            coefficients = _fit(g, chosen_z, target)
            if coefficients[-1] >= 0:
                options.append((Candidate("lag", "-tau u_c'", _held_out(
                    g, chosen_z, target, folds, count), (float(coefficients[-1]),)),
                    g, chosen_z))
            elif not selected:
                negative_lag = float(coefficients[-1])
        used = {c.label for c in selected}
        for name in term_names:
            if name in used:
                continue
            g = np.hstack([chosen_g, term_columns[name]])
            z = np.hstack([chosen_z, term_instruments[name]])
            coefficients = _fit(g, z, target)
            options.append((Candidate("term", name, _held_out(g, z, target, folds, count),
                                      (float(coefficients[-1]),)), g, z))
        nu = peak_frequency(residual)
        if nu is not None:
            pair = sinusoid_columns(nu)
            g, z = np.hstack([chosen_g, pair]), np.hstack([chosen_z, pair])
            coefficients = _fit(g, z, target)
            options.append((Candidate("sinusoid", f"sin/cos({nu:.3g} t)",
                                      _held_out(g, z, target, folds, count),
                                      tuple(float(c) for c in coefficients[-2:]), nu),
                            g, z))
        if periodic_g.shape[1] and "periodic" not in kinds:
            g, z = np.hstack([chosen_g, periodic_g]), np.hstack([chosen_z, periodic_g])
            coefficients = _fit(g, z, target)
            options.append((Candidate("periodic", f"harmonics 1-{HARMONICS} of omega",
                                      _held_out(g, z, target, folds, count),
                                      tuple(float(c) for c in coefficients[-6:])), g, z))
        if not options:
            break
        options.sort(key=lambda item: item[0].held_out)
        if not selected:
            tried = tuple(item[0] for item in options)
        best = options[0][0].held_out
        if best > (1 - IMPROVEMENT) * held:
            break
        simple = min((item for item in options if item[0].held_out <= PARSIMONY * best),
                     key=lambda item: (order[item[0].kind], item[0].held_out))
        candidate, chosen_g, chosen_z = simple
        selected.append(candidate)
        held = candidate.held_out
    theta = _fit(chosen_g, chosen_z, target)[:len(cfg.basis)]
    lag_held_out = math.nan
    if any(c.kind == "lag" for c in selected):
        lag_held_out = held
    elif lag_fit > 0:
        lag_held_out = _held_out(np.hstack([chosen_g, lag_column]), chosen_z, target, folds,
                                 count)
    return HypothesisComparison(
        float(time[0]), end, count, basis_held, tuple(selected), held, tried, negative_lag,
        lag_fit, lag_held_out, excitation, lag_excitation, tuple(float(v) for v in weakest),
        tuple(float(v) for v in weakest_lag), tuple(float(v) for v in theta))
