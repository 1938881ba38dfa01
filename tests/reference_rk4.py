"""An independent fixed-step RK4 of the lesson's experiment (Section 12).

Written from the lesson's equations without importing the library, so that the
library's solve_ivp results can be checked against it.  Pure Python floats, as
in the lesson's own script.
"""

from __future__ import annotations

import math


def lesson_rk4(hidden: bool, *, dt: float = 0.001, final_time: float = 20.0,
               theta: tuple[float, float] = (0.8, -0.4), k: float = 3.0,
               gammas: tuple[float, float] = (4.0, 1.5), tau: float = 0.12,
               leakage: float = 0.0, x0: float = 0.25,
               disturbance: float = 0.08) -> dict[str, list[float]]:
    """Integrate the lesson's closed loop; return time, r, x, z, a, b, u on the grid."""
    th1, th2 = theta
    g1, g2 = gammas

    def reference(t: float) -> tuple[float, float]:
        return 0.6 * math.sin(0.5 * t), 0.3 * math.cos(0.5 * t)

    def command(t: float, s: list[float]) -> float:
        x, _, a, b = s
        r, rd = reference(t)
        return -a * x - b * x**3 + rd - k * (x - r)

    def rate(t: float, s: list[float]) -> list[float]:
        x, z, a, b = s
        r, _ = reference(t)
        e = x - r
        u = command(t, s)
        da = g1 * x * e - leakage * a
        db = g2 * x**3 * e - leakage * b
        if hidden:
            return [th1 * x + th2 * x**3 + z + disturbance * math.sin(4.0 * t),
                    (u - z) / tau, da, db]
        return [th1 * x + th2 * x**3 + u, 0.0, da, db]

    count = round(final_time / dt) + 1
    out: dict[str, list[float]] = {key: [] for key in ("time", "r", "x", "z", "a", "b", "u")}
    s = [x0, 0.0, 0.0, 0.0]
    for i in range(count):
        t = i * dt
        for key, value in zip(("time", "r", "x", "z", "a", "b", "u"),
                              (t, reference(t)[0], *s, command(t, s))):
            out[key].append(value)
        if i + 1 == count:
            break
        k1 = rate(t, s)
        k2 = rate(t + dt / 2, [v + dt / 2 * d for v, d in zip(s, k1)])
        k3 = rate(t + dt / 2, [v + dt / 2 * d for v, d in zip(s, k2)])
        k4 = rate(t + dt, [v + dt * d for v, d in zip(s, k3)])
        s = [v + dt / 6 * (p + 2 * q + 2 * w + y) for v, p, q, w, y in zip(s, k1, k2, k3, k4)]
    return out
