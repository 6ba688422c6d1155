"""exo_scoring.

Scores of exostack runs from a bag or a trajectory: tracking and effort metrics, walker9's falls
and Table 2, prosthesis3's energy and penalties, their plots.
"""
