"""The structural audit of Section 10: seven questions answered with computed evidence.

:func:`audit_plant` simulates one plant under the controller (or takes a given
trajectory) and answers the lesson's seven questions for a defensible design
report.  Each answer carries the numbers behind it, and every piece of evidence
says where it comes from:

* **online** -- computable by a running loop from what the controller has (the
  measured state, its own command, the reference, the estimates).  These are the
  monitors of :mod:`adaptive_audit.monitors`: the input channel's lag ``k tau_hat``,
  the residual the basis leaves (held out), the estimates' drift, and the
  excitations; and the comparison of what explains that residual
  (:func:`~adaptive_audit.monitors.compare_hypotheses`).  **The verdict rests on
  these.**
* **simulation only** -- needs what only a simulation knows (the true ``theta``,
  the actuator state ``z``, ``tau``, ``d``): the Lyapunov budget of Section 4,
  ``sup |Delta|``, the true ``k tau``.  They explain the verdict; they do not
  make it.

The verdict (:class:`Verdict`) names the assumption that failed:

* *revise the model class* -- an assumption of Section 3 failed, and the reasons
  name it: a lag in the input channel (assumption 1: an actuator state raises the
  relative degree), a function of ``x`` outside the basis with its best-matching
  shape (assumption 5), the state outside the stated domain or the command
  outside the actuator's range (assumption 8);
* *inconclusive* -- the run cannot decide: the reference does not excite the
  basis (the verdict names the direction it misses and a reference that would
  excite it), a lag cannot be told from the basis, or the residual is periodic at
  the reference's harmonics, where Section 8 says an input and a structure read
  the same;
* *robust modification needed* -- the structure holds, but an exogenous input (a
  disturbance, sensor noise) is present: Section 6's ``Delta``, no failed
  assumption; the design is defensible only with a stated residual bound and a
  robust modification (Section 5; Ioannou and Sun, 1996, Ch. 8);
* *justified* -- none of these.

The package's modules: :mod:`.findings` (the questions, the assumptions, the
verdict and what an audit holds), :mod:`.thresholds` (what it judges against),
:mod:`.budget` (Section 4's identity term by term), :mod:`.plant`
(:func:`audit_plant`), :mod:`.screens` (audits of randomized plants) and
:mod:`.truth` (the audit of plants whose cause is known, judged against a truth
file written before it ran).
"""

from adaptive_audit.audit.budget import LyapunovBudget, lyapunov_budget
from adaptive_audit.audit.findings import (
    ASSUMPTIONS,
    QUESTIONS,
    AuditAnswer,
    MonitorReading,
    StructuralAudit,
    Verdict,
)
from adaptive_audit.audit.plant import audit_plant
from adaptive_audit.audit.screens import SCREENS, ScreenRow, screen_audit
from adaptive_audit.audit.thresholds import AuditThresholds
from adaptive_audit.audit.truth import TruthScreen, judge, load_truth, screen_truth

__all__ = ["AuditThresholds", "MonitorReading", "AuditAnswer", "StructuralAudit", "Verdict",
           "QUESTIONS", "ASSUMPTIONS", "SCREENS", "ScreenRow", "LyapunovBudget",
           "audit_plant", "lyapunov_budget", "screen_audit", "TruthScreen", "judge",
           "load_truth", "screen_truth"]
