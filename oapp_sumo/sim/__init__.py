"""The co-simulation with SUMO: the adapter (the only code that imports libsumo/traci), SUMO's
command line and files, the loop, callbacks and recording."""
