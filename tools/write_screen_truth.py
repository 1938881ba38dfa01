"""Write the truth screen: plants whose cause is known by construction, and what is right.

The file ``src/adaptive_audit/audit/screen_truth.json`` lists every plant of the
screen (its configuration changes and scenario), what is wrong with it by
construction, and the verdicts that count as right, decided here from the plant's
construction alone, before the audit runs on any of them.  ``screen_truth`` in the
library reads the file and audits the plants; it never writes the file.

How "material" is decided (from the construction, not from the audit):

* a lag: ``k tau >= 0.15`` is material, ``k tau < 0.08`` is not, between is a grey zone;
* a term ``c psi(x)`` outside the basis: the RMS of what the basis cannot reproduce of
  it on the reference's range, ``c psi(r) - P c psi(r)`` with ``P`` the least-squares
  projection on the basis evaluated on ``r(t)`` over one period;
* a disturbance ``A sin(nu t)``: its RMS after the monitors' filter
  ``F(s) = lambda^2/(s + lambda)^2``, ``A |F(j nu)| / sqrt(2)``;
* sensor noise: the RMS of its filtered rate ``s F(s) n``, from the noise model's
  own sinusoids.

A residual of RMS at or above ``MATERIAL`` [x/s] is material, below ``IMMATERIAL`` it
is not, between is grey.  Grey plants are audited and reported, and judged against
nothing.

Usage: python tools/write_screen_truth.py [--seed N --out FILE]
(rewrites the package's file with the default seed; run once, then commit)
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

import numpy as np

from adaptive_audit.models import BASIS_FUNCTIONS, noise_components

ROOT = Path(__file__).resolve().parent.parent
TARGET = ROOT / "src" / "adaptive_audit" / "audit" / "screen_truth.json"
SEED = 2027
MATERIAL = 0.02
IMMATERIAL = 0.005
LAMBDA = 10.0
WINDOW_PERIODS = 4

#: Bases the matched plants draw from: pairs a sinusoidal reference excites.
WELL_POSED = [("x", "x^3"), ("x", "x^2"), ("x", "cos(x)"), ("1", "x"), ("x^3", "cos(x)")]


def term_size(shape: str, coefficient: float, basis: tuple[str, str], amplitude: float) -> float:
    """RMS of the part of ``coefficient * shape(r)`` the basis cannot reproduce on r."""
    r = amplitude * np.sin(np.linspace(0.0, 2 * math.pi, 4001)[:-1])
    psi = coefficient * BASIS_FUNCTIONS[shape](np, r)
    columns = np.stack([BASIS_FUNCTIONS[name](np, r) for name in basis], axis=1)
    left = psi - columns @ np.linalg.lstsq(columns, psi, rcond=None)[0]
    return float(np.sqrt(np.mean(left**2)))


def disturbance_size(amplitude: float, frequency: float) -> float:
    return amplitude * LAMBDA**2 / (LAMBDA**2 + frequency**2) / math.sqrt(2)


def noise_size(amplitude: float, seed: int, bandwidth: float = 50.0) -> float:
    """RMS of ``s F(s)`` applied to the noise: each sinusoid has RMS ``amplitude/sqrt(32)``
    (together RMS ``amplitude``), and ``|j nu F(j nu)| = nu lambda^2/(lambda^2 + nu^2)``."""
    frequencies, _ = noise_components(bandwidth, seed)
    gains = frequencies * LAMBDA**2 / (LAMBDA**2 + frequencies**2)
    return float(amplitude * math.sqrt(np.mean(gains**2)))


def grade(size: float) -> str:
    return "material" if size >= MATERIAL else ("immaterial" if size < IMMATERIAL else "grey")


def lag_grade(k_tau: float) -> str:
    return "material" if k_tau >= 0.15 else ("immaterial" if k_tau < 0.08 else "grey")


JUSTIFIED, ROBUST = "justified", "robust modification needed"
REVISE, INCONCLUSIVE = "revise the model class", "inconclusive"


def rule(verdict: str, must: tuple[int, ...] = (), may: tuple[int, ...] = ()) -> dict:
    """Right when the verdict is ``verdict`` and ``must <= failed <= must | may``."""
    return {"verdict": verdict, "must_fail": list(must), "may_fail": list(may)}


def accepted(causes: dict[str, str], group: str, harmonic: int = 0) -> list[dict] | str:
    """The verdicts that are right for a plant with these causes (or "any" when grey)."""
    if "grey" in causes.values():
        return "any"
    if causes.get("excitation") == "missing" or group == "lag-theta0":
        return [rule(INCONCLUSIVE)]
    if group == "matched-theta0":
        # as for lag-theta0: with theta = 0 a lag's column is nearly F r, so the run
        # cannot say that no lag is there
        return [rule(JUSTIFIED), rule(INCONCLUSIVE)]
    if group == "slow-disturbance":
        # an input, not a function of x: never a failed assumption; within one window
        # it may not be told from a slow drift
        return [rule(ROBUST), rule(INCONCLUSIVE)]
    if group == "harmonic":
        # Section 8: at a harmonic of a one-frequency reference an input and a
        # structure read the same; at the reference's own frequency the input is
        # absorbed into theta_hat and leaves nothing to see
        rules = [rule(INCONCLUSIVE), rule(ROBUST)]
        if harmonic == 1 or causes["disturbance"] == "immaterial":
            rules.append(rule(JUSTIFIED))
        return rules
    must = tuple(n for cause, n in (("lag", 1), ("term", 5)) if causes.get(cause) == "material")
    if must:
        return [rule(REVISE, must, (8,))]
    if "material" in (causes.get("disturbance"), causes.get("noise")):
        return [rule(ROBUST)]
    if causes.get("lag") == "immaterial":
        return [rule(JUSTIFIED), rule(ROBUST)]
    return [rule(JUSTIFIED)]


def main(seed: int = SEED, target: Path | None = None) -> None:
    target = TARGET if target is None else target
    rng = np.random.default_rng(seed)
    plants: list[dict] = []

    def base(basis: tuple[str, str] = ("x", "x^3")) -> dict:
        scale = float(np.exp(rng.uniform(math.log(0.25), math.log(4.0))))
        return {"theta1": round(float(rng.uniform(0.3, 1.5)), 4),
                "theta2": round(float(rng.uniform(-0.8, 0.4)), 4),
                "feedback_gain": round(float(rng.uniform(1.5, 5.0)), 4),
                "gamma1": round(4.0 * scale, 4), "gamma2": round(1.5 * scale, 4),
                "reference_amplitude": round(float(rng.uniform(0.3, 1.2)), 4),
                "reference_frequency": round(float(rng.uniform(0.3, 1.2)), 4),
                "x0": round(float(rng.uniform(-0.5, 0.5)), 4),
                "noise_amplitude": round(float(rng.uniform(0.0, 0.002)), 5),
                "noise_seed": int(rng.integers(0, 4)),
                "disturbance_amplitude": 0.0, "basis": list(basis)}

    def add(group: str, scenario: str, changes: dict, causes: dict[str, str],
            separable: bool = True, note: str = "", harmonic: int = 0) -> None:
        plants.append({"id": f"{group}-{sum(p['group'] == group for p in plants) + 1:02d}",
                       "group": group, "scenario": scenario, "changes": changes,
                       "causes": causes, "separable": separable, "note": note,
                       "accept": accepted(causes, group, harmonic)})

    def lag(changes: dict, k_tau: float) -> None:
        changes["actuator_time_constant"] = round(k_tau / changes["feedback_gain"], 6)

    for _ in range(20):
        changes = base(WELL_POSED[int(rng.integers(len(WELL_POSED)))])
        add("matched", "matched", changes, {})
    for _ in range(3):
        changes = base()
        changes.update(theta1=0.0, theta2=0.0)
        add("matched-theta0", "matched", changes, {})
    for low, high, count in ((0.15, 1.5, 20), (0.02, 0.08, 6), (0.08, 0.15, 4)):
        for _ in range(count):
            changes = base()
            k_tau = float(np.exp(rng.uniform(math.log(low), math.log(high))))
            lag(changes, k_tau)
            add("lag", "hidden", changes, {"lag": lag_grade(k_tau)})
    for _ in range(3):
        changes = base()
        changes.update(theta1=0.0, theta2=0.0)
        lag(changes, float(rng.uniform(0.3, 1.0)))
        add("lag-theta0", "hidden", changes, {"lag": "material"}, separable=False,
            note="with theta = 0 the lag's column is nearly F r: not separable from the "
                 "basis under a one-frequency reference")
    shapes = ["x^2", "1", "cos(x)", "x|x|", "tanh(x)", "sin(x)"]
    for index in range(24):
        changes = base()
        shape = shapes[index % len(shapes)]
        coefficient = round(float(rng.choice([-1, 1]) * rng.uniform(0.1, 0.8)), 4)
        changes.update(unmodeled_term=shape, unmodeled_coefficient=coefficient)
        size = term_size(shape, coefficient, ("x", "x^3"), changes["reference_amplitude"])
        add("term", "matched", changes, {"term": grade(size)},
            note=f"unreproducible RMS {size:.3g}")

    def harmonic_distance(nu: float, omega: float) -> float:
        resolution = 2 * math.pi / (WINDOW_PERIODS * 2 * math.pi / omega)
        return min(abs(nu - m * omega) for m in range(0, 4)) / resolution

    made = 0
    while made < 20:
        changes = base()
        nu = float(np.exp(rng.uniform(math.log(0.1), math.log(20.0))))
        if harmonic_distance(nu, changes["reference_frequency"]) < 2.0:
            continue
        amplitude = round(float(rng.uniform(0.05, 0.3)), 4)
        changes.update(disturbance_amplitude=amplitude, disturbance_frequency=round(nu, 4))
        add("disturbance", "matched", changes,
            {"disturbance": grade(disturbance_size(amplitude, nu))})
        made += 1
    for m in (1, 2, 3):
        for offset in (0.0, 0.5, -0.5):
            changes = base()
            omega = changes["reference_frequency"]
            resolution = omega / WINDOW_PERIODS
            amplitude = round(float(rng.uniform(0.1, 0.3)), 4)
            changes.update(disturbance_amplitude=amplitude,
                           disturbance_frequency=round(m * omega + offset * resolution, 6))
            add("harmonic", "matched", changes,
                {"disturbance": grade(disturbance_size(amplitude, m * omega))},
                separable=False, note=f"at harmonic {m} of the reference, "
                                      f"{offset:+g} frequency bins", harmonic=m)
    for _ in range(8):
        changes = base()
        amplitude = round(float(np.exp(rng.uniform(math.log(0.003), math.log(0.08)))), 5)
        changes["noise_amplitude"] = amplitude
        add("noise", "matched", changes,
            {"noise": grade(noise_size(amplitude, changes["noise_seed"]))})
    for _ in range(4):
        changes = base()
        k_tau = float(np.exp(rng.uniform(math.log(0.2), math.log(1.0))))
        lag(changes, k_tau)
        nu = 4.0 + float(rng.uniform(0, 6))
        changes.update(disturbance_amplitude=0.15, disturbance_frequency=round(nu, 4))
        add("lag+disturbance", "hidden", changes,
            {"lag": lag_grade(k_tau), "disturbance": grade(disturbance_size(0.15, nu))})
    for _ in range(3):
        changes = base()
        coefficient = round(float(rng.uniform(0.3, 0.8)), 4)
        nu = 4.0 + float(rng.uniform(0, 6))
        changes.update(unmodeled_term="x^2", unmodeled_coefficient=coefficient,
                       disturbance_amplitude=0.15, disturbance_frequency=round(nu, 4))
        add("term+disturbance", "matched", changes,
            {"term": grade(term_size("x^2", coefficient, ("x", "x^3"),
                                     changes["reference_amplitude"])),
             "disturbance": grade(disturbance_size(0.15, nu))})
    for _ in range(3):
        changes = base()
        coefficient = round(float(rng.uniform(0.3, 0.8)), 4)
        k_tau = float(np.exp(rng.uniform(math.log(0.2), math.log(1.0))))
        lag(changes, k_tau)
        changes.update(unmodeled_term="1", unmodeled_coefficient=coefficient)
        add("lag+term", "hidden", changes,
            {"lag": lag_grade(k_tau),
             "term": grade(term_size("1", coefficient, ("x", "x^3"),
                                     changes["reference_amplitude"]))})
    for basis in (("x", "sin(x)"), ("x", "tanh(x)")):
        for _ in range(2):
            changes = base(basis)
            changes["reference_amplitude"] = round(float(rng.uniform(0.3, 0.8)), 4)
            add("collinear", "matched", changes, {"excitation": "missing"}, separable=False,
                note="on |x| <= 0.8 the two functions are nearly proportional")
    for scenario in ("matched", "matched", "hidden"):
        changes = base()
        changes["reference_frequency"] = 0.0
        if scenario == "hidden":
            lag(changes, 0.4)
        add("constant-reference", scenario, changes, {"excitation": "missing"},
            separable=False, note="a constant reference excites nothing")
    # the ends of the disturbance range, drawn last so that the plants above keep their
    # draws: below 0.3 rad/s a period outlasts the window and the input reads as a slow
    # drift (not separable from a slow term), at 15-20 rad/s the filter attenuates it
    for _ in range(3):
        changes = base()
        nu = float(rng.uniform(0.1, 0.3))
        amplitude = round(float(rng.uniform(0.15, 0.3)), 4)
        changes.update(disturbance_amplitude=amplitude, disturbance_frequency=round(nu, 4))
        add("slow-disturbance", "matched", changes,
            {"disturbance": grade(disturbance_size(amplitude, nu))}, separable=False,
            note="a period longer than the window: a slow drift")
    for _ in range(2):
        changes = base()
        nu = float(rng.uniform(15.0, 20.0))
        amplitude = round(float(rng.uniform(0.2, 0.3)), 4)
        changes.update(disturbance_amplitude=amplitude, disturbance_frequency=round(nu, 4))
        add("disturbance", "matched", changes,
            {"disturbance": grade(disturbance_size(amplitude, nu))})
    # sensor noise with a lag, a term or a disturbance, drawn last: the noise raises the
    # residual every candidate is measured against, and a material cause must still be
    # found under it
    for _ in range(8):
        changes = base()
        k_tau = float(np.exp(rng.uniform(math.log(0.15), math.log(1.0))))
        lag(changes, k_tau)
        amplitude = round(float(np.exp(rng.uniform(math.log(0.005), math.log(0.05)))), 5)
        changes["noise_amplitude"] = amplitude
        add("lag+noise", "hidden", changes,
            {"lag": lag_grade(k_tau), "noise": grade(noise_size(amplitude,
                                                                changes["noise_seed"]))})
    noisy_shapes = ["x^2", "1", "x|x|", "cos(x)"]
    for index in range(8):
        changes = base()
        shape = noisy_shapes[index % len(noisy_shapes)]
        coefficient = round(float(rng.choice([-1, 1]) * rng.uniform(0.2, 0.8)), 4)
        amplitude = round(float(np.exp(rng.uniform(math.log(0.005), math.log(0.05)))), 5)
        changes.update(unmodeled_term=shape, unmodeled_coefficient=coefficient,
                       noise_amplitude=amplitude)
        size = term_size(shape, coefficient, ("x", "x^3"), changes["reference_amplitude"])
        add("term+noise", "matched", changes,
            {"term": grade(size), "noise": grade(noise_size(amplitude, changes["noise_seed"]))},
            note=f"unreproducible RMS {size:.3g}")
    made = 0
    while made < 4:
        changes = base()
        nu = float(np.exp(rng.uniform(math.log(0.5), math.log(12.0))))
        if harmonic_distance(nu, changes["reference_frequency"]) < 2.0:
            continue
        amplitude = round(float(rng.uniform(0.05, 0.3)), 4)
        noise = round(float(np.exp(rng.uniform(math.log(0.005), math.log(0.05)))), 5)
        changes.update(disturbance_amplitude=amplitude, disturbance_frequency=round(nu, 4),
                       noise_amplitude=noise)
        add("disturbance+noise", "matched", changes,
            {"disturbance": grade(disturbance_size(amplitude, nu)),
             "noise": grade(noise_size(noise, changes["noise_seed"]))})
        made += 1
    # louder noise, 0.04 to 0.08, drawn last: what a relative improvement rule misses
    for index in range(12):
        changes = base()
        amplitude = round(float(rng.uniform(0.04, 0.08)), 5)
        changes["noise_amplitude"] = amplitude
        noise = grade(noise_size(amplitude, changes["noise_seed"]))
        if index % 2 == 0:
            k_tau = float(np.exp(rng.uniform(math.log(0.15), math.log(1.0))))
            lag(changes, k_tau)
            add("lag+loud-noise", "hidden", changes, {"lag": lag_grade(k_tau), "noise": noise})
        else:
            shape = noisy_shapes[(index // 2) % len(noisy_shapes)]
            coefficient = round(float(rng.choice([-1, 1]) * rng.uniform(0.3, 0.8)), 4)
            changes.update(unmodeled_term=shape, unmodeled_coefficient=coefficient)
            size = term_size(shape, coefficient, ("x", "x^3"), changes["reference_amplitude"])
            add("term+loud-noise", "matched", changes, {"term": grade(size), "noise": noise},
                note=f"unreproducible RMS {size:.3g}")
    document = {
        "about": __doc__.split("\n\n")[0],
        "seed": seed, "material": MATERIAL, "immaterial": IMMATERIAL,
        "right": "a verdict is right when it matches one of the plant's accept rules: the "
                 "same verdict, and must_fail <= failed assumptions <= must_fail | may_fail "
                 "(\"any\" for grey plants: reported, judged against nothing)",
        "rules": {
            "lag": "k tau >= 0.15 material, < 0.08 immaterial",
            "term": "RMS of c psi(r) the basis cannot reproduce on r over one period",
            "disturbance": "A |F(j nu)| / sqrt(2), F(s) = 100/(s + 10)^2",
            "noise": "RMS of s F(s) n from the noise model's sinusoids",
        },
        "plants": plants,
    }
    target.write_text(json.dumps(document, indent=1) + "\n", encoding="utf-8")
    print(f"wrote {len(plants)} plants to {target}")


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed", type=int, default=SEED)
    parser.add_argument("--out", type=Path, default=None)
    arguments = parser.parse_args()
    main(arguments.seed, arguments.out)
