"""The SUMO adapter: finding SUMO's programs, building and reading networks, writing route
files, the libsumo / TraCI backends, and reading SUMO's outputs. The only layer that
imports libsumo, traci or sumolib."""
