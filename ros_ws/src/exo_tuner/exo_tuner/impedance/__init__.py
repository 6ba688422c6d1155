"""Knee impedance of ``prosthesis3`` by NSBBO (Khademi et al. 2018, sections V-VII).

Each candidate is simulated headless for one walk with the ``impedance`` law and scored
(``exo_scoring.prosthesis``); the objectives, all minimized, are eq. 28's

    F = [phi + f1, -f2, f3]

with f1 the RMS knee tracking error (rad, eq. 21), f2 the final capacitor energy (J, eq. 22),
phi the capacitor-voltage penalty (eq. 23) and f3 the hyperextension static penalty (eqs 25-27).

One module per part, each importing only those before it:

* ``variables``: the decision variables (Table III's domain in log10) and their decoding into
  ``ImpedanceParams``, spline profiles fitted to the domain;
* ``settings``: ``ImpedanceTuningConfig``, one tuning run, and the walk it evaluates on;
* ``evaluation``: one walk per candidate and its scores, eq. 28's objectives, the pymoo problem;
* ``search``: NSBBO over the problem, the control-rate check and the choice of a point (eq. 34);
* ``report``: the chosen point's parameter file, the run's JSON summary, Fig. 3's plot;
* ``comparison``: two runs' fronts compared (Table VII, Fig. 9).
"""
