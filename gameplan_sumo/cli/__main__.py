"""``python -m gameplan_sumo.cli``: the gameplan-sumo command."""

from . import main

if __name__ == "__main__":  # pragma: no cover
    main()
