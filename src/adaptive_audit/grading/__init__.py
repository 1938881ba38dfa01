"""Assigning the exercises and grading a class's submissions.

* :mod:`~adaptive_audit.grading.roster`: the roster and each student's variant;
* :mod:`~adaptive_audit.grading.assign`: the student notebooks, per student;
* :mod:`~adaptive_audit.grading.sandbox`: bubblewrap around each submission's kernel;
* :mod:`~adaptive_audit.grading.worker`: runs inside the sandbox: executes a notebook
  and extracts its answers as data;
* :mod:`~adaptive_audit.grading.grader`: the batch: parallel, resumable, gradebook;
* :mod:`~adaptive_audit.grading.feedback`: feedback per student and the summary;
* :mod:`~adaptive_audit.grading.cluster`: the same jobs on a Dask cluster;
* :mod:`~adaptive_audit.grading.lms`: grades and feedback for Canvas and Moodle
  (reading the graded folder: :mod:`~adaptive_audit.grading.graded`; the feedback
  zips: :mod:`~adaptive_audit.grading.bundles`).
"""
