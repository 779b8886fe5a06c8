"""What a run reports: the paper's claims with their verdicts, the datasets' tables and the
Markdown report (``REPORT.md``)."""
