"""Defaults of ``compare`` (the command and the API), apart from the study code so that
the command line can show them without loading it."""

DEFAULT_STRATEGIES = ("sumo", "gameplan")
#: Seeds 1..N by default: the crossing's compare takes about a minute on 2 cores.
DEFAULT_SEEDS = 5
