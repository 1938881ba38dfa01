"""The plants of the lesson's Sections 6-9, beyond the case study's model family.

* :mod:`.backstepping` -- Problem 3's strict-feedback plant: adaptive backstepping
  against the naive cancellation, and the actuator-aware design (Section 6);
* :mod:`.failure_models` -- the failure-mode table's plants (Section 17);
* :mod:`.rohrs` -- the Rohrs counterexample (unmodelled dynamics);
* :mod:`.nonlinear_parameterization` -- ``f(x, theta)`` nonlinear in ``theta``
  (Section 7);
* :mod:`.indistinguishability` -- plants that agree on the data (Section 8);
* :mod:`.approximation` -- the Gaussian RBF controller on a compact set (Section 9);
* :mod:`.nonlinearities` -- the example nonlinearities, written once;
* :mod:`.integration` -- the one integration helper they share: ``solve_ivp`` on a
  fixed output grid, a terminal event at a state bound, ``NaN`` after an escape.

The case study's own plant family (``x' = theta^T phi(x) + u``, the hidden actuator)
is the core: :mod:`adaptive_audit.models` and :mod:`adaptive_audit.simulate`.
"""
