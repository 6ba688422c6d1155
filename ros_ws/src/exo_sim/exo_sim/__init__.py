"""exo_sim.

Simulation engines of exostack: the headless lockstep loop (the reference) and the batched and
compiled engines.
"""
