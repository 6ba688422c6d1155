"""The Q/R study with walker9's Rosenbrock-W step falls where it falls with a converged RK4."""

from __future__ import annotations

from dataclasses import replace

from exo_tuner import sweep

# (law, Q/R, seed) -> the fall-time bound, s, of the Rosenbrock step (walker9's default, 4
# substeps) against RK4 at 10 substeps. Measured on the study's 96 type 1 runs (4 seeds): the
# Rosenbrock step's falls differ from RK4 at 10 substeps' by a median of 0.002 s (90th
# percentile 0.17 s), RK4 at 5 substeps' by 0.066 s (0.76 s); single LQR runs switch the gait
# cycle they fall in (7.4 s or 9.3 s) on differences of either size, so these cases are the
# study's runs whose fall is not on such an edge.
FALL_CASES = {
    ("pd", 1.0, 0): 0.05,
    ("pd", 100.0, 1): 0.05,
    ("periodic_lqr", 0.01, 0): 0.1,
    ("periodic_lqr", 1.0, 2): 0.1,
}


def test_the_q_r_study_falls_with_the_rosenbrock_step_where_it_falls_with_rk4() -> None:
    base = sweep.PAPER_BASE
    runs = [sweep.SweepRun(law, ratio, "type1", seed, base=base) for law, ratio, seed in FALL_CASES]
    assert base.plant.integrator == ""  # walker9's default: the Rosenbrock step
    fine = replace(base, plant=replace(base.plant, integrator="rk4", substeps=10))
    got = sweep.run_sweep(runs, 1, lambda done, total: None, 8)
    want = sweep.run_sweep([replace(r, base=fine) for r in runs], 1, lambda done, total: None, 8)
    for case, a, b in zip(FALL_CASES, got, want, strict=True):
        assert a.time_to_fall_s is not None and b.time_to_fall_s is not None, case
        assert abs(a.time_to_fall_s - b.time_to_fall_s) <= FALL_CASES[case], (case, a, b)
