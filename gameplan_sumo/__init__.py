"""gameplan-sumo: game-theoretic, behaviour-aware junction management for Eclipse SUMO.

Layers (each importable without the ones after it):
- pure core: ``units``, ``scenario``, ``population``, ``observation``, ``junctions``, ``deadlock``;
- SUMO side: ``sumo_tools`` (binaries), ``networks`` (build), ``demand`` (routes),
  ``backend`` (libsumo / TraCI), ``metrics`` (SUMO outputs), ``runner``;
- ``cli``: the ``gameplan-sumo`` command.
"""

__version__ = "0.1.0"
