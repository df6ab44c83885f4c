"""The report: sections of tables and figures drawn from the run's own artifacts."""
