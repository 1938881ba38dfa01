"""Interactive explorers for the lessons where a parameter is the point (issue #14).

Each explorer simulates with the library's public functions and draws into one
figure whose artists it updates in place when a control moves:

* :func:`lyapunov_explorer` (notebook 02): Gamma and k; the Lyapunov identity holds;
* :func:`residuals_explorer` (notebook 03): the residual bound, k, sigma, projection;
* :func:`rohrs_explorer` (notebook 04): the Rohrs loop's reference and leakage;
* :func:`case_study_explorer` (notebook 09): tau, Gamma, k and the disturbance on
  either plant, with the audit's online monitors.

The core library never imports this package; it needs ipywidgets (the ``explore``
extra) only to show sliders.
"""

from adaptive_audit.explorers.base import EXTRA_NOTE, Choice, Control, Explorer
from adaptive_audit.explorers.case_study import case_study_explorer
from adaptive_audit.explorers.lyapunov import lyapunov_explorer
from adaptive_audit.explorers.residuals import residuals_explorer
from adaptive_audit.explorers.rohrs import rohrs_explorer

__all__ = ["EXTRA_NOTE", "Choice", "Control", "Explorer", "lyapunov_explorer",
           "residuals_explorer", "rohrs_explorer", "case_study_explorer"]
