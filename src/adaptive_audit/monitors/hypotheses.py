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

where each hypothesis adds its own columns ``h_j``: ``-s/(tau s + 1) u_c`` for a lag
(coefficient ``tau``, the column built with the ``tau`` that its own
instrumental-variable fit returns), a
candidate ``psi(x)`` from a dictionary of even and odd shapes for a term outside
the basis (:data:`~adaptive_audit.models.BASIS_FUNCTIONS` less the basis), a
sinusoid ``sin, cos (nu t)`` at a frequency found in the residual's spectrum for an
exogenous input.  Hypotheses are compared by **cross-validation over whole
reference periods**: each period in turn is predicted by the fit to the others
(Stone, 1974; Ljung, 1999, Ch. 16; Soderstrom and Stoica, 1989, Ch. 11; the
instrumental-variable fit itself, Soderstrom and Stoica, 1989, Ch. 8).  What this
tests, and what it does not: a column that fits noise, or an aperiodic input, in
some periods does not predict another, so such a choice is paid for by the
held-out error.  In periodic steady state, though, the periods are near-replicas,
and any periodic shape fitted on three predicts the fourth: the choice *among*
periodic shapes (which term of the dictionary) is decided by the fit, not tested
out of sample, and nearly collinear terms can share a residual (the audit then
names them together).  The lag's ``tau`` and a sinusoid's frequency are fitted on
the whole window, and the held-out RMS of the model chosen is the one that chose
it: both make the reported held-out RMS optimistic.

Forward selection: starting from the basis, the candidate that most lowers the
held-out RMS is added while it lowers it by at least :data:`IMPROVEMENT`, until
the held-out RMS is below the material level (the calibrated threshold).  Among
candidates that improve enough and are as good as the best (a held-out RMS within
:data:`PARSIMONY` of the best's, and at least ``1/PARSIMONY^2`` of the squared
error the best removes: under sensor noise every model's RMS is alike), a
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
from dataclasses import dataclass, replace

import numpy as np

from adaptive_audit.models import BASIS_FUNCTIONS, regressor
from adaptive_audit.monitors.identification import (
    FILTER_BANDWIDTH,
    PERIODS,
    SETTLING_TIME,
    causal_filter,
    monitor_window,
)
from adaptive_audit.simulate import Trajectory

__all__ = ["IMPROVEMENT", "PARSIMONY", "HARMONICS", "Candidate", "HypothesisComparison",
           "compare_hypotheses"]

#: The longest lag [s] the comparison fits, and the size of the grid that
#: brackets its fit.
_LONGEST_LAG = 20.0
_LAG_GRID = 30

#: How far [frequency bins of the window] from a harmonic of the reference the
#: residual's spectral peak is looked for, and the closest a refined sinusoid may be.
_NEAR = 0.75
_CLOSEST = 0.25

#: A candidate is added only if it lowers the held-out RMS by this fraction.
IMPROVEMENT = 0.1

#: Candidates within this factor of the best held-out RMS, and removing at least
#: ``1/PARSIMONY^2`` of the squared error the best removes, count as equally good;
#: the simplest of them is chosen.
PARSIMONY = 1.25

#: Harmonics of the reference (0 to this) that a function of ``x`` fills in steady
#: state; spectral peaks near them are not searched for an exogenous sinusoid.
HARMONICS = 3

#: The most terms forward selection adds.
_STEPS = 3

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
        Its coefficients in the final model, fitted jointly with the basis and the
        other selected candidates over the whole window (``tau_hat`` [s] for a lag).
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
        ``tau_hat`` [s] of the first-order fit, the basis and ``-tau u_c'`` over the
        whole window, whether or not the residual is material: what a plant without
        a lag reads (a selected lag's own ``tau_hat`` is the exact fit's, in its
        :class:`Candidate`).
    lag_blind : float
        The shortest lag [s] that would leave a material held-out residual once the
        basis has absorbed what it can of it, to first order: ``material`` over the
        held-out RMS the basis leaves of the unit column ``-u_c'``.  A lag shorter
        than this is not seen in the residual (only in :attr:`tau_hat`); infinite
        when the basis absorbs the column entirely.
    lag_exact : float
        ``tau_hat`` [s] of the exact lag fitted with the final model (NaN when no
        positive lag fits).
    lag_held_out : float
        Held-out RMS [x/s] of the final model with the lag added, fitted exactly
        (NaN when no positive lag fits): a lag that lowers ``held_out`` by
        :data:`IMPROVEMENT` is real even where the residual is below the material
        level.
    excitation : float
        Smallest eigenvalue of the normalised correlation matrix of the instrumented
        basis columns (0 to 1).
    lag_excitation : float
        The same with the first-order lag column ``-u_c'`` added: how well a lag can be
        told from the basis.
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
    lag_blind: float
    lag_exact: float
    lag_held_out: float
    excitation: float
    lag_excitation: float
    weakest_direction: tuple[float, ...]
    lag_weakest_direction: tuple[float, ...]
    theta: tuple[float, ...]

    def found(self, kind: str) -> Candidate | None:
        """The selected candidate of ``kind``, or None."""
        return next((c for c in self.selected if c.kind == kind), None)

    @property
    def lag_explains(self) -> bool:
        """Whether a lag is selected, or lowers the final held-out RMS by
        :data:`IMPROVEMENT` (real even where the residual is below the material level)."""
        return self.found("lag") is not None or \
            self.lag_held_out <= (1 - IMPROVEMENT) * self.held_out

    @property
    def tau_hat(self) -> float:
        """The lag [s] the comparison stands behind.

        A selected lag's ``tau_hat``; else the exact fit's where the lag explains
        part of the residual out of sample (:attr:`lag_explains`); else the
        first-order fit :attr:`lag_fit`, what a plant without a lag reads (an exact
        fit there would chase noise).
        """
        lag = self.found("lag")
        if lag is not None:
            return lag.coefficients[0]
        return self.lag_exact if self.lag_explains else self.lag_fit


def _fit(columns: np.ndarray, instruments: np.ndarray, target: np.ndarray) -> np.ndarray:
    """Two-stage least squares: project the columns on the instruments, then fit."""
    projected = instruments @ np.linalg.lstsq(instruments, columns, rcond=None)[0]
    return np.linalg.lstsq(projected, target, rcond=None)[0]


def _squared_errors(columns: np.ndarray, instruments: np.ndarray, target: np.ndarray,
                    folds: np.ndarray, count: int) -> np.ndarray:
    """Each sample's squared error, its fold predicted by the fit to the other folds."""
    errors = np.empty(len(target))
    for fold in range(count):
        train = folds != fold
        beta = _fit(columns[train], instruments[train], target[train])
        errors[~train] = (target[~train] - columns[~train] @ beta) ** 2
    return errors


def _held_out(columns: np.ndarray, instruments: np.ndarray, target: np.ndarray,
              folds: np.ndarray, count: int) -> float:
    """RMS of each fold's target predicted by the fit to the other folds."""
    return math.sqrt(float(np.mean(_squared_errors(columns, instruments, target, folds,
                                                   count))))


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
                       bandwidth: float = FILTER_BANDWIDTH,
                       window: float | None = None) -> HypothesisComparison:
    """Compare the lag, state-term and exogenous hypotheses on ``run``'s online signals.

    Uses the measured state ``x + n``, the command ``u_c`` and the reference ``r``
    only; nothing the plant hides.

    Parameters
    ----------
    run : Trajectory
        At least ``settling`` plus the monitors' window
        (:func:`~adaptive_audit.monitors.identification.default_window`) long.
    material : float
        Held-out RMS [x/s] below which the residual is immaterial and selection
        stops (the calibrated threshold).
    settling, bandwidth : float
        Earliest start of the window [s]; ``lambda`` of the filter [rad/s].
    window : float, optional
        The window [s]; the monitors' default when omitted.  It is split into as many
        folds as it holds whole reference periods (at least two; :data:`PERIODS`
        under a constant reference).

    Raises
    ------
    ValueError
        If the run is too short for the window, or the window holds less than two
        reference periods.

    Returns
    -------
    HypothesisComparison
    """
    from scipy.optimize import brentq  # here: scipy loads slowly, and importing the
    from scipy.signal import lfilter  # package should not pay for it

    cfg = run.config
    start, end = monitor_window(cfg, end=float(run.time[-1]), settling=settling,
                                window=window)
    omega_r = cfg.reference_frequency
    count = PERIODS if window is None or omega_r <= 0 else \
        int((end - start) * omega_r / (2 * math.pi) + 1e-9)
    if count < 2:
        raise ValueError(f"the hypothesis comparison needs a window of at least two reference "
                         f"periods ({4 * math.pi / omega_r:.3g} s); got {end - start:.3g} s.")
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

    command_rate = -rate(command)
    first_order = cut(command_rate)[:, None]
    columns_by_tau: dict[float, np.ndarray] = {}

    def exact_column(tau: float) -> np.ndarray:
        """``-F s/(tau s + 1) u_c``: the first-order column through ``1/(tau s + 1)``,
        discretised by the same bilinear rule (which maps a product of transfer
        functions to the product of their discretisations)."""
        if tau not in columns_by_tau:
            gain = dt / (2 * tau + dt)
            columns_by_tau[tau] = cut(lfilter([gain, gain], [1.0, (dt - 2 * tau) / (dt + 2 * tau)],
                                              command_rate))[:, None]
        return columns_by_tau[tau]

    def fit_lag(g: np.ndarray, z: np.ndarray) -> tuple[float, np.ndarray]:
        """The lag that explains the target with the columns ``g``: ``(tau, column)``.

        The lag exactly, ``z - u_c = -tau s/(tau s + 1) u_c``: the first-order column
        ``-tau u_c'`` underestimates tau by O((omega tau)^2), which at k tau ~ 1
        reads as a residual.  Where the first-order coefficient is not positive it is
        returned with its column (no lag; a negative one is refused by the caller).
        Else tau is a fixed point of the instrumental-variable fit: the column is
        built with tau, and its fitted coefficient must be tau again (an iterated
        instrumental-variable estimate of a model nonlinear in tau; Soderstrom and
        Stoica, 1989, Ch. 8; in closed loop, Ch. 10).  The instruments, built from the
        reference, are uncorrelated with the sensor noise, so to first order the noise
        that feedback of the measured state puts into ``u_c`` does not bias tau as it
        can bias a least-squares fit.  Of several fixed points above the first-order
        estimate, the one that leaves the smallest in-sample residual is taken (a
        least-squares choice among IV solutions).  Where the grid shows no fixed
        point, tau is the grid's point nearest one; a first-order estimate beyond
        :data:`_LONGEST_LAG` is clipped to it.
        """
        first = float(_fit(np.hstack([g, first_order]), z, target)[-1])
        if not first > 0:
            return first, first_order

        def excess(tau: float) -> float:
            return float(_fit(np.hstack([g, exact_column(tau)]), z, target)[-1]) - tau

        def misfit(tau: float) -> float:
            g_tau = np.hstack([g, exact_column(tau)])
            return float(np.mean((target - g_tau @ _fit(g_tau, z, target)) ** 2))

        # every fixed point above the first-order estimate, bracketed on a
        # logarithmic grid and found by Brent's method; the one that fits best
        grid = np.geomspace(min(first, _LONGEST_LAG), _LONGEST_LAG, _LAG_GRID)
        values = [excess(float(tau)) for tau in grid]
        roots = [float(brentq(excess, grid[i], grid[i + 1], xtol=1e-9, rtol=1e-7))
                 for i in range(len(grid) - 1)
                 if values[i] == 0 or values[i] * values[i + 1] < 0]
        if not roots:
            roots = [float(grid[int(np.argmin(np.abs(values)))])]
        tau = min(roots, key=misfit)
        return tau, exact_column(tau)

    # what a plant without a lag reads: the linear first-order fit with the basis
    lag_fit = float(_fit(np.hstack([base_g, first_order]), base_z, target)[-1])
    # how long a lag must be before the basis cannot absorb it below the material level
    unit_left = _held_out(base_g, base_z, first_order[:, 0], folds, count)
    lag_blind = material / unit_left if unit_left > 0 else math.inf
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
        """The residual's strongest frequency off the reference's low harmonics.

        The spectrum's peak is looked for more than :data:`_NEAR` frequency bins
        from every harmonic ``m omega`` (m = 0 to :data:`HARMONICS`), and refined
        within a bin by the residual power a fitted pair removes, never closer than
        :data:`_CLOSEST` bins to a harmonic: at a harmonic itself the input is the
        periodic candidate's.
        """
        step = float(time[1] - time[0])
        spectrum = np.abs(np.fft.rfft((residual - residual.mean()) * np.hanning(len(residual))))
        freqs = 2 * np.pi * np.fft.rfftfreq(len(residual), step)
        resolution = 2 * np.pi / (time[-1] - time[0])
        harmonics = [m * omega for m in range(0, HARMONICS + 1)] if omega > 0 else [0.0]

        def clear(nu: float | np.ndarray, bins: float) -> bool | np.ndarray:
            return np.all([np.abs(nu - h) > bins * resolution for h in harmonics], axis=0)

        allowed = clear(freqs, _NEAR) & (freqs < lam * 2)
        if not allowed.any():
            return None
        index = int(np.argmax(np.where(allowed, spectrum, -1.0)))
        best, best_left = None, math.inf
        for nu in np.linspace(freqs[index] - resolution, freqs[index] + resolution, 41):
            if nu <= 0 or not clear(nu, _CLOSEST):
                continue
            pair = np.stack([np.sin(nu * time), np.cos(nu * time)], axis=1)
            left = residual - pair @ np.linalg.lstsq(pair, residual, rcond=None)[0]
            power = float(left @ left)
            if power < best_left:
                best, best_left = float(nu), power
        return best

    excitation, weakest = _excitation(base_g, base_z)
    # whether a lag can be told from the basis, judged on a lag's own shape (the
    # first-order column), not on the shape of whatever tau the data gave
    lag_excitation, weakest_lag = _excitation(np.hstack([base_g, first_order]), base_z)

    def rms(errors: np.ndarray) -> float:
        return math.sqrt(float(errors.mean()))

    def scored(kind: str, label: str, g: np.ndarray, z: np.ndarray, width: int,
               frequency: float = math.nan) -> tuple[Candidate, np.ndarray, np.ndarray,
                                                     np.ndarray]:
        """A candidate with its columns: its fit over the window, its fold errors."""
        coefficients = _fit(g, z, target)
        errors = _squared_errors(g, z, target, folds, count)
        return (Candidate(kind, label, rms(errors),
                          tuple(float(c) for c in coefficients[-width:]), frequency),
                g, z, errors)

    chosen_g, chosen_z = base_g, base_z
    errors = _squared_errors(chosen_g, chosen_z, target, folds, count)
    basis_held = held = rms(errors)
    selected: list[Candidate] = []
    tried: tuple[Candidate, ...] = ()
    negative_lag = math.nan
    order = {"lag": 0, "term": 0, "sinusoid": 1, "periodic": 2}
    for _step in range(_STEPS):
        if held <= material:
            break
        beta = _fit(chosen_g, chosen_z, target)
        residual = target - chosen_g @ beta
        options = []
        kinds = {c.kind for c in selected}
        if "lag" not in kinds:
            # the lag fitted afresh with the model so far (a term can mask it)
            tau_step, column = fit_lag(chosen_g, chosen_z)
            if tau_step > 0:
                options.append(scored("lag", "-tau u_c'", np.hstack([chosen_g, column]),
                                      chosen_z, 1))
            elif tau_step < 0 and not selected:
                negative_lag = tau_step
        used = {c.label for c in selected}
        for name in term_names:
            if name not in used:
                options.append(scored("term", name, np.hstack([chosen_g, term_columns[name]]),
                                      np.hstack([chosen_z, term_instruments[name]]), 1))
        nu = peak_frequency(residual)
        if nu is not None:
            pair = sinusoid_columns(nu)
            options.append(scored("sinusoid", f"sin/cos({nu:.3g} t)",
                                  np.hstack([chosen_g, pair]), np.hstack([chosen_z, pair]),
                                  2, nu))
        if periodic_g.shape[1] and "periodic" not in kinds:
            options.append(scored("periodic", f"harmonics 1-{HARMONICS} of omega",
                                  np.hstack([chosen_g, periodic_g]),
                                  np.hstack([chosen_z, periodic_g]), periodic_g.shape[1]))
        if not options:
            break
        options.sort(key=lambda item: item[0].held_out)
        if not selected:
            tried = tuple(item[0] for item in options)
        real = [item for item in options
                if item[3].mean() <= (1 - IMPROVEMENT) ** 2 * errors.mean()]
        if not real:
            break
        best = real[0][0].held_out
        gain = errors.mean() - real[0][3].mean()
        # the simplest among those that improve enough and are as good as the best: a
        # held-out RMS within PARSIMONY of the best's, and (where noise gives every
        # model a similar RMS) at least 1/PARSIMONY^2 of the squared error it removes
        candidate, chosen_g, chosen_z, errors = min(
            (item for item in real if item[0].held_out <= PARSIMONY * best
             and errors.mean() - item[3].mean() >= gain / PARSIMONY**2),
            key=lambda item: (order[item[0].kind], item[0].held_out))
        selected.append(candidate)
        held = candidate.held_out
    final = _fit(chosen_g, chosen_z, target)
    theta = final[:len(cfg.basis)]
    # each selected candidate's coefficients in the final model, fitted jointly (the
    # columns follow the basis in the order of selection)
    position, refitted = len(cfg.basis), []
    for candidate in selected:
        width = len(candidate.coefficients)
        refitted.append(replace(candidate, coefficients=tuple(
            float(c) for c in final[position:position + width])))
        position += width
    selected = refitted
    lag_held_out, lag_exact = math.nan, math.nan
    if any(c.kind == "lag" for c in selected):
        lag_held_out = held
        lag_exact = next(c for c in selected if c.kind == "lag").coefficients[0]
    else:
        tau_final, column = fit_lag(chosen_g, chosen_z)
        if tau_final > 0:
            lag_exact = tau_final
            lag_held_out = _held_out(np.hstack([chosen_g, column]), chosen_z, target, folds,
                                     count)
    return HypothesisComparison(
        float(time[0]), end, count, basis_held, tuple(selected), held, tried, negative_lag,
        lag_fit, lag_blind, lag_exact, lag_held_out, excitation, lag_excitation,
        tuple(float(v) for v in weakest),
        tuple(float(v) for v in weakest_lag), tuple(float(v) for v in theta))
