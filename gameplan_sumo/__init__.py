"""gameplan-sumo: game-theoretic, behaviour-aware junction management for Eclipse SUMO.

Layers, each importing only the ones below it (checked in CI with import-linter, see
``.importlinter``):

- ``cli``: the ``gameplan-sumo`` command (parse, call, print);
- ``study``: sweeps, profile evaluation, reports, statistics;
- ``run``: one run (prepare, step loop, summary, result files);
- ``sumo``: the SUMO adapter (binaries, networks, libsumo / TraCI backends, outputs);
- ``config``: the scenario schema, scenario and sweep files, bundled data;
- ``drivers``: the simulated humans (population, demand, reactions);
- ``control``: auctions, bidders, the turn controller, strategies, deadlock detection;
- ``behavior``: behaviour profiles (CMetric);
- ``model``: snapshots, commands, the network model, active agents, seeds, errors.
"""

__version__ = "0.1.0"
