"""Scoring of exostack runs: pure metrics, and the extraction of run data from a bag."""
