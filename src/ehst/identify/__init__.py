"""The plant's parameters from a lab's recorded test (``ehst identify``, docs/identification.md).

Modules: ``data`` (the recorded test: reading, checks), ``signals`` (velocity, spool,
pose from the readings), ``closed_form`` (least squares on the flow equation and the
equations of motion), ``output_error`` (the windowed simulation fit), ``uncertainty``
(intervals and what the data cannot separate), ``parameters`` (what may be identified and
what each needs), ``scenario_file`` (the identified scenario written back), ``identification``
(the whole method), ``figures``.
"""

from .data import DataError, RecordedTest, read_recorded_test

__all__ = ["DataError", "RecordedTest", "read_recorded_test"]
