"""The instructor's material for adaptive-audit's exercises: not for students.

* :mod:`.hidden` -- the hidden checks (their inputs and expected values);
* :mod:`.discrimination` -- each check's correct answers and plausible wrong ones;
* :mod:`.reference_code` -- worked answers to the implemented problems, as a student's
  cell.

Install it next to ``adaptive-audit`` (``pip install ./instructor`` from the course
repository) or point the grader at it (``adaptive-audit grade --instructor PATH``,
or the ``ADAPTIVE_AUDIT_INSTRUCTOR`` environment variable).  The ``adaptive-audit``
wheel students install does not contain it.
"""
