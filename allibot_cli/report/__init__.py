"""`allibot report`: the paper's results table and figures, straight from the trial database.

- :func:`gather_report` (:mod:`.gather`): one :class:`StudyReport` per study;
- :func:`text_table` / :func:`markdown_table` (:mod:`.table`): the table;
- :func:`write_report` (:mod:`.documents`): report.md, report.html (self-contained), report.json
  and the PNG figures (:mod:`.figures`).

Importing this package imports neither Optuna nor matplotlib; the functions do.
"""

from allibot_cli.report.documents import WrittenReport, write_report
from allibot_cli.report.gather import Report, Speed, StudyReport, gather_report
from allibot_cli.report.table import markdown_table, text_table

__all__ = [
    "Report",
    "Speed",
    "StudyReport",
    "WrittenReport",
    "gather_report",
    "markdown_table",
    "text_table",
    "write_report",
]
