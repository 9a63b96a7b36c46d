"""The HTML report of a run: reads only the run's files (CSV, JSON), never the code that made them."""

from report.render import render_run

__all__ = ["render_run"]
