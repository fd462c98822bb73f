"""One run: prepare (check and plan), the step loop, the typed summary, the run folder's files."""

from .loop import Observer, run
from .prepare import PreparedRun, prepare_run
from .summary import RunSummary

__all__ = ["Observer", "PreparedRun", "RunSummary", "prepare_run", "run"]
