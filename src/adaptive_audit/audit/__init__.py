"""The structural audit of Section 10: seven questions answered with computed evidence.

:func:`audit_plant` simulates one plant under the controller (or takes a given
trajectory) and answers the lesson's seven questions for a defensible design
report.  Each answer carries the numbers behind it, and every piece of evidence
says where it comes from:

* **online** -- computable by a running loop from what the controller has (the
  measured state, its own command, the reference, the estimates).  These are the
  monitors of :mod:`adaptive_audit.monitors`: the input channel's lag ``k tau_hat``,
  the exogenous residual that neither the basis nor a lag explains, the
  estimates' drift, and the excitation.  **The verdict rests on these.**
* **simulation only** -- needs what only a simulation knows (the true ``theta``,
  the actuator state ``z``, ``tau``, ``d``): the Lyapunov budget of Section 4,
  ``sup |Delta|``, the true ``k tau``.  They explain the verdict; they do not
  make it.

The verdict (:class:`Verdict`) names the assumption that failed:

* *revise the model class* -- the input channel has a lag (Section 3, assumption 1:
  an actuator state raises the relative degree), the state left the stated domain
  or the command the actuator's range (assumption 8), or the loop was not exciting
  enough to test the model at all;
* *robust modification needed* -- the structure holds, but an exogenous input
  (a disturbance, sensor noise, a term outside the basis) is present: the exact
  cancellation of Section 4 no longer proves convergence, and the design is
  defensible only with a stated residual bound and a robust modification
  (Section 5; Ioannou and Sun, 1996, Ch. 8);
* *justified* -- no online monitor flags.

The package's modules: :mod:`.findings` (the questions, the assumptions, the
verdict and what an audit holds), :mod:`.thresholds` (what it judges against),
:mod:`.budget` (Section 4's identity term by term), :mod:`.plant`
(:func:`audit_plant`) and :mod:`.screens` (audits of randomized plants).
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

__all__ = ["AuditThresholds", "MonitorReading", "AuditAnswer", "StructuralAudit", "Verdict",
           "QUESTIONS", "ASSUMPTIONS", "SCREENS", "ScreenRow", "LyapunovBudget",
           "audit_plant", "lyapunov_budget", "screen_audit"]
