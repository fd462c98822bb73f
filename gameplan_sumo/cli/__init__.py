"""The ``gameplan-sumo`` command: parses options, calls the library, prints. Nothing else.

Exit codes: 0 success; 1 a run failed while simulating; 2 bad input (scenario, network,
SUMO option, output folder), reported in one line before anything is simulated or written;
130 interrupted.
"""

from . import misc_commands, run_commands, study_commands, verify_command
from .common import EXIT_BAD_INPUT, EXIT_RUN_FAILED, main

__all__ = [
    "EXIT_BAD_INPUT",
    "EXIT_RUN_FAILED",
    "main",
    "misc_commands",
    "run_commands",
    "study_commands",
    "verify_command",
]
