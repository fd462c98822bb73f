"""The pure vocabulary every layer shares: what sensors see (:class:`Snapshot`), what a
controller may ask of a vehicle (commands), the network's junctions and conflicts, the one
definition of an active agent, the run's named random streams, and the bad-input error.

Nothing here imports SUMO, sumolib or any other layer of the package.
"""
