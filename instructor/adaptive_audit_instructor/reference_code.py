"""Worked answers to the problems a student implements, written as a student's cell.

Problems 3, 5 and 6 ask for functions the student writes with numpy and scipy
(:attr:`~adaptive_audit.exercises.spec.Answer.implement`): a result that calls into
``adaptive_audit`` earns nothing.  The checks' reference answers and correct
alternatives for those functions are therefore code a student could have typed: the
source below, executed in a fresh namespace named ``__main__`` as a notebook cell is
(:func:`student_namespace`), so the extraction's library watch sees exactly what it
would see in a submission.  Instructor material: not part of the package students
install.
"""

from __future__ import annotations

import functools
from typing import Any

__all__ = ["SOURCE", "student_namespace"]

SOURCE = '''
import math

import numpy as np
from scipy.integrate import solve_ivp


def returns(value):
    """A function that ignores its arguments: a student's hard-coded answer."""
    return lambda *arguments: value


# -- Problem 3 (c): the tuning-function backstepping law --------------------------------

def backstepping_law(x1, x2, theta_hat, r, r_dot, r_ddot, c1, c2, gamma):
    z1 = x1 - r
    alpha = -c1 * z1 - theta_hat * x1**2 + r_dot
    z2 = x2 - alpha
    d_alpha_dx1 = -c1 - 2 * theta_hat * x1
    tuning = z1 * x1**2 - z2 * d_alpha_dx1 * x1**2
    theta_hat_dot = gamma * tuning
    u = (-z1 - c2 * z2 + d_alpha_dx1 * (x2 + theta_hat * x1**2)
         - x1**2 * theta_hat_dot + c1 * r_dot + r_ddot)
    return u, theta_hat_dot


def backstepping_law_as_array(*arguments):
    return np.array(backstepping_law(*arguments))


def backstepping_law_as_list(*arguments):
    return list(backstepping_law(*arguments))


def _law_with(x1, x2, theta_hat, r, r_dot, r_ddot, c1, c2, gamma, cross=1.0, c2_sign=1.0,
              tuning=True, rate_term=True):
    z1 = x1 - r
    z2 = x2 - (-c1 * z1 - theta_hat * x1**2 + r_dot)
    d_alpha_dx1 = -c1 - 2 * theta_hat * x1
    if tuning:
        rate = gamma * (z1 * x1**2 - z2 * d_alpha_dx1 * x1**2)
    else:
        rate = gamma * x1**2 * z1
    u = (-cross * z1 - c2_sign * c2 * z2 + d_alpha_dx1 * (x2 + theta_hat * x1**2)
         - (x1**2 * rate if rate_term else 0.0) + c1 * r_dot + r_ddot)
    return u, rate


# wrong laws a student might write: each drops or flips one term
def law_without_cross_term(*a):
    return _law_with(*a, cross=0.0)


def law_with_plus_c2(*a):
    return _law_with(*a, c2_sign=-1.0)


def law_without_tuning_function(*a):
    return _law_with(*a, tuning=False)


def law_without_estimate_rate_term(*a):
    return _law_with(*a, rate_term=False)


def law_naive(x1, x2, theta_hat, r, r_dot, r_ddot, c1, c2, gamma):
    return (-theta_hat * x1**2 - c1 * (x1 - r) - c2 * (x2 - r_dot) + r_ddot,
            gamma * x1**2 * (x1 - r))


def law_c1_for_c2(x1, x2, theta_hat, r, r_dot, r_ddot, c1, c2, gamma):
    return backstepping_law(x1, x2, theta_hat, r, r_dot, r_ddot, c1, c1, gamma)


def law_gamma_fixed(x1, x2, theta_hat, r, r_dot, r_ddot, c1, c2, gamma):
    return backstepping_law(x1, x2, theta_hat, r, r_dot, r_ddot, c1, c2, 2.0)


def law_from_library(*a):
    from adaptive_audit.plants.backstepping import simulate_strict_feedback

    simulate_strict_feedback("backstepping", final_time=0.01)
    return backstepping_law(*a)


# -- Problem 3 (d): the naive design's escape, by solve_ivp with a terminal event -------

def naive_escape_time(theta, x1_0):
    def rate(t, s):
        x1, x2, theta_hat = s
        r, r_dot = 0.5 * np.sin(0.5 * t), 0.25 * np.cos(0.5 * t)
        r_ddot = -0.125 * np.sin(0.5 * t)
        z1 = x1 - r
        u = -theta_hat * x1**2 - 2 * z1 - 2 * (x2 - r_dot) + r_ddot
        return [x2 + theta * x1**2, u, 2 * x1**2 * z1]

    def escape(t, s):
        return abs(s[0]) - 50.0
    escape.terminal = True
    run = solve_ivp(rate, (0.0, 20.0), [x1_0, 0.0, 0.0], method="DOP853", rtol=1e-10,
                    atol=1e-12, events=escape)
    return float(run.t_events[0][0]) if run.t_events[0].size else math.inf


def naive_escape_from(theta, x1_0, x2_0):
    def rate(t, s):
        x1, x2, theta_hat = s
        r, r_dot = 0.5 * np.sin(0.5 * t), 0.25 * np.cos(0.5 * t)
        z1 = x1 - r
        u = -theta_hat * x1**2 - 2 * z1 - 2 * (x2 - r_dot) - 0.125 * np.sin(0.5 * t)
        return [x2 + theta * x1**2, u, 2 * x1**2 * z1]

    def escape(t, s):
        return abs(s[0]) - 50.0
    escape.terminal = True
    run = solve_ivp(rate, (0.0, 20.0), [x1_0, x2_0, 0.0], rtol=1e-10, atol=1e-12,
                    events=escape)
    return float(run.t_events[0][0]) if run.t_events[0].size else math.inf


# wrong escape times a student might compute
def escape_late(theta, x1_0):
    return naive_escape_time(theta, x1_0) + 0.1


def escape_x2_started_at_x1(theta, x1_0):
    return naive_escape_from(theta, x1_0, x1_0)


def escape_at_the_lesson_numbers(theta, x1_0):
    return naive_escape_time(1.0, 1.5)


def escape_from_library(theta, x1_0):
    from adaptive_audit.plants.backstepping import simulate_strict_feedback

    return simulate_strict_feedback("naive", theta=theta, x0=(x1_0, 0.0)).divergence_time


def escape_at_blow_up(theta, x1_0):
    """No |x1| = 50 stop: the time at which the solver gives up on the blow-up."""
    def rate(t, s):
        x1, x2, theta_hat = s
        r, r_dot = 0.5 * np.sin(0.5 * t), 0.25 * np.cos(0.5 * t)
        z1 = x1 - r
        u = -theta_hat * x1**2 - 2 * z1 - 2 * (x2 - r_dot) - 0.125 * np.sin(0.5 * t)
        return [x2 + theta * x1**2, u, 2 * x1**2 * z1]

    with np.errstate(all="ignore"):
        run = solve_ivp(rate, (0.0, 20.0), [x1_0, 0.0, 0.0], method="DOP853", rtol=1e-10,
                        atol=1e-12)
    return float(run.t[-1]) if run.status != 0 else math.inf


def naive_escape_time_rk4(theta, x1_0, dt=1e-3):
    def rate(t, s):
        x1, x2, theta_hat = s
        r, r_dot = 0.5 * math.sin(0.5 * t), 0.25 * math.cos(0.5 * t)
        r_ddot = -0.125 * math.sin(0.5 * t)
        z1 = x1 - r
        u = -theta_hat * x1**2 - 2 * z1 - 2 * (x2 - r_dot) + r_ddot
        return np.array([x2 + theta * x1**2, u, 2 * x1**2 * z1])

    s, t = np.array([x1_0, 0.0, 0.0]), 0.0
    while t < 20.0:
        k1 = rate(t, s)
        k2 = rate(t + dt / 2, s + dt / 2 * k1)
        k3 = rate(t + dt / 2, s + dt / 2 * k2)
        k4 = rate(t + dt, s + dt * k3)
        new = s + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        if abs(new[0]) >= 50.0:  # between two steps: interpolate the crossing
            return t + dt * (50.0 - abs(s[0])) / (abs(new[0]) - abs(s[0]))
        s, t = new, t + dt
    return math.inf


# -- Problem 5: the hidden-actuator loop, by solve_ivp on the 0.001 s grid --------------

def mismatch_sup_window(tau, start=0.0, amplitude=0.0):
    theta1, theta2, k, gamma1, gamma2 = 0.8, -0.4, 3.0, 4.0, 1.5

    def command(t, s):
        x, a, b, _ = s
        return -a * x - b * x**3 + 0.3 * np.cos(0.5 * t) - k * (x - 0.6 * np.sin(0.5 * t))

    def rate(t, s):
        x, a, b, z = s
        e = x - 0.6 * np.sin(0.5 * t)
        return [theta1 * x + theta2 * x**3 + z + amplitude * np.sin(4 * t), gamma1 * x * e,
                gamma2 * x**3 * e, (command(t, s) - z) / tau]

    grid = np.linspace(start, 20.0, int(round((20.0 - start) / 0.001)) + 1)
    run = solve_ivp(rate, (0.0, 20.0), [0.25, 0.0, 0.0, 0.0], rtol=1e-10, atol=1e-12,
                    t_eval=grid)
    return float(np.max(np.abs(run.y[3] - command(grid, run.y))))


def mismatch_sup(tau):
    return mismatch_sup_window(tau, start=15.0)


# wrong suprema a student might compute
def mismatch_sup_whole_run(tau):
    return mismatch_sup_window(tau, start=0.0)


def mismatch_sup_lesson_tau(tau):
    return mismatch_sup(0.1)


def mismatch_sup_with_disturbance(tau):
    return mismatch_sup_window(tau, start=15.0, amplitude=0.08)


def mismatch_sup_from_library(tau):
    from adaptive_audit import Configuration, residual_bound, simulate

    run = simulate(Configuration(actuator_time_constant=tau, disturbance_amplitude=0.0),
                   "hidden")
    return residual_bound(run, 5.0)


def mismatch_sup_rk4(tau, dt=1e-3):
    theta1, theta2, k, gamma1, gamma2 = 0.8, -0.4, 3.0, 4.0, 1.5

    def rate(t, s):
        x, a, b, z = s
        r, r_dot = 0.6 * math.sin(0.5 * t), 0.3 * math.cos(0.5 * t)
        e = x - r
        u_c = -a * x - b * x**3 + r_dot - k * e
        return np.array([theta1 * x + theta2 * x**3 + z, gamma1 * x * e, gamma2 * x**3 * e,
                         (u_c - z) / tau]), u_c

    s, largest = np.array([0.25, 0.0, 0.0, 0.0]), 0.0
    for step in range(20001):
        t = step * dt
        k1, u_c = rate(t, s)
        if step >= 15000:
            largest = max(largest, abs(s[3] - u_c))
        k2 = rate(t + dt / 2, s + dt / 2 * k1)[0]
        k3 = rate(t + dt / 2, s + dt / 2 * k2)[0]
        k4 = rate(t + dt, s + dt * k3)[0]
        s = s + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return largest


# -- Problem 6 (c): reference governors --------------------------------------------------

def governor(r, r_dot):
    radius = 1.8  # the state overshoots the governed reference by up to about 0.2
    return radius * math.tanh(r / radius), r_dot / math.cosh(r / radius) ** 2


def governor_numpy(r, r_dot):
    radius = 1.5
    return np.array([radius * np.tanh(r / radius), r_dot / np.cosh(r / radius) ** 2])


def governor_clip(r, r_dot):
    radius = 1.7
    return (min(max(r, -radius), radius), r_dot if abs(r) < radius else 0.0)


# wrong governors a student might write
def governor_none(r, r_dot):
    return r, r_dot


def governor_clip_at_edge(r, r_dot):
    return (min(max(r, -2.0), 2.0), r_dot if abs(r) < 2.0 else 0.0)


def governor_clip_19(r, r_dot):
    return (min(max(r, -1.9), 1.9), r_dot if abs(r) < 1.9 else 0.0)


def governor_zero(r, r_dot):
    return 0.0, 0.0


def governor_rate_passed_through(r, r_dot):
    return 1.8 * math.tanh(r / 1.8), r_dot


def governor_tanh_2(r, r_dot):
    return 2.0 * math.tanh(r / 2.0), r_dot / math.cosh(r / 2.0) ** 2


def governor_scaled(r, r_dot):
    return 0.6 * r, 0.6 * r_dot  # tuned to the problem's amplitude of about 3


def governor_switching_off(r, r_dot):
    return (r, r_dot) if abs(r) <= 0.5 else (0.0, 0.0)  # jumps at |r| = 0.5


def governor_with_a_spike(r, r_dot):
    # a good governor, but an absurd rate at r = 0 (the solver then stops early)
    if r == 0.0:
        return 0.0, 1e308
    return governor(r, r_dot)


def governor_from_library(r, r_dot):
    from adaptive_audit.plants.approximation import GaussianNetwork

    GaussianNetwork.on_domain((-2.0, 2.0), 15)
    return governor(r, r_dot)
'''


@functools.cache
def student_namespace() -> dict[str, Any]:
    """:data:`SOURCE` run as a notebook cell runs: a fresh namespace named ``__main__``."""
    namespace: dict[str, Any] = {"__name__": "__main__"}
    exec(compile(SOURCE, "<student cell>", "exec"), namespace)
    return namespace
