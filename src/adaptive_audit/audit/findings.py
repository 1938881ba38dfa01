"""What a structural audit holds: Section 10's questions, Section 3's assumptions, the verdict.

An audit (:class:`StructuralAudit`) answers the seven :data:`QUESTIONS` (each an
:class:`AuditAnswer` with the figures behind it), reads the monitors (each a
:class:`MonitorReading`, online or simulation-only) and concludes with a
:class:`Verdict` that names the failed :data:`ASSUMPTIONS`.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, field

from adaptive_audit.audit.budget import LyapunovBudget
from adaptive_audit.audit.thresholds import AuditThresholds
from adaptive_audit.configuration import Configuration, Scenario
from adaptive_audit.formatting import rounded
from adaptive_audit.monitors import PlantIdentification
from adaptive_audit.monitors.hypotheses import HypothesisComparison
from adaptive_audit.simulate import Trajectory

__all__ = ["QUESTIONS", "ASSUMPTIONS", "Verdict", "MonitorReading", "AuditAnswer",
           "StructuralAudit", "ROUNDING", "RESOLVED"]

#: Below these an audit's figure is zero up to rounding (an exact cancellation's
#: remainder) or up to the integration's error (a monitor reading on a plant without its
#: effect, the Lyapunov budget's defect): its digits would describe the machine, not the
#: plant, so the answers print the bound instead; the evidence keeps the value.  At the
#: default tolerances (rtol 1e-10) such readings are 1e-10 to 1e-7; the thresholds they
#: are compared with are 1e-2 and above.
ROUNDING = 1e-12
RESOLVED = 1e-6

#: The seven questions of Section 10, in the lesson's order.
QUESTIONS = (
    "Which plant functions are known exactly, and which coefficients are unknown?",
    "Where does every uncertain term enter the state equations?",
    "Which identity produces the parameter-error regressor in the Lyapunov derivative?",
    "What residual remains after the adaptive cancellation?",
    "What bound is assumed for that residual, and over what state domain?",
    "What prevents actuator saturation, hidden dynamics, or noise from invalidating "
    "the proof?",
    "What is monitored online to detect departure from the assumed model class?",
)

#: Section 3's eight structural assumptions, numbered as in the lesson.
ASSUMPTIONS = (
    "Known relative degree",
    "Known control direction",
    "Nonvanishing input effectiveness",
    "Matched uncertainty or recursive strict-feedback structure",
    "Usable parameterization",
    "Minimum-phase or stable internal dynamics",
    "Availability of required signals",
    "Validity domain",
)


class Verdict(enum.StrEnum):
    """The audit's conclusion for one plant.

    * ``JUSTIFIED``: no residual is material, the loop excites the basis and a lag
      can be told from it (what the run cannot see is in ``limitations``);
    * ``ROBUST``: the structure holds, but an exogenous input (Section 6's
      ``Delta``) is present; no assumption failed, the proof needs a residual bound
      and a robust modification;
    * ``REVISE``: an assumption of Section 3 failed, and the reasons name it;
    * ``INCONCLUSIVE``: the run cannot decide (not exciting enough, or causes that
      Section 8 says online data cannot separate); the reasons say what is missing
      and what reference would decide.
    """

    JUSTIFIED = "justified"
    ROBUST = "robust modification needed"
    REVISE = "revise the model class"
    INCONCLUSIVE = "inconclusive"



@dataclass(frozen=True)
class MonitorReading:
    """One piece of evidence: its value, threshold, whether it flagged, and its source.

    ``online`` is True when a running loop can compute it from its own signals;
    False when it needs what only a simulation knows.
    """

    name: str
    value: float
    threshold: float
    flagged: bool
    meaning: str
    units: str = ""
    online: bool = True

    def shown(self, spec: str = ".3g") -> str:
        """The value in the format ``spec``, or ``0 (to 1e-6)`` below
        :data:`RESOLVED`."""
        return rounded(self.value, spec, floor=RESOLVED)


@dataclass(frozen=True)
class AuditAnswer:
    """The answer to one of the seven questions, with the figures behind it."""

    number: int
    question: str
    answer: str
    evidence: dict[str, float | bool | str] = field(default_factory=dict)



@dataclass(frozen=True, eq=False)
class StructuralAudit:
    """The audit of one plant."""

    scenario: Scenario
    config: Configuration
    thresholds: AuditThresholds
    answers: tuple[AuditAnswer, ...]
    monitors: tuple[MonitorReading, ...]
    conclusion: Verdict
    reasons: tuple[str, ...]
    failed_assumptions: tuple[int, ...]
    identification: PlantIdentification
    budget: LyapunovBudget
    simulation_evidence: tuple[MonitorReading, ...]
    trajectory: Trajectory = field(repr=False)
    notes: tuple[str, ...] = ()
    hypotheses: HypothesisComparison | None = None
    exogenous: tuple[str, ...] = ()
    limitations: tuple[str, ...] = ()
    #: One remedy per reason, in the reasons' order.
    remedies: tuple[str, ...] = ()

    @property
    def justified(self) -> bool:
        """Whether the verdict is ``JUSTIFIED``."""
        return self.conclusion is Verdict.JUSTIFIED

    @property
    def verdict(self) -> str:
        """One sentence: the conclusion and why."""
        if self.conclusion is Verdict.JUSTIFIED:
            return ("The adaptive design is justified for this plant: the basis leaves no "
                    "material residual, the run excites the basis, and a lag can be told "
                    "from it (what this run cannot see, such as an input at the "
                    "reference's own frequency, is listed in its limitations: Section 8).")
        if self.conclusion is Verdict.ROBUST:
            return ("The model class holds, but " + "; ".join(self.reasons)
                    + ": the design needs a stated residual bound and a robust modification "
                    "(Sections 5 and 6).")
        if self.conclusion is Verdict.INCONCLUSIVE:
            return "Inconclusive: " + "; ".join(self.reasons) + "."
        return "Revise the model class: " + "; ".join(self.reasons) + "."
