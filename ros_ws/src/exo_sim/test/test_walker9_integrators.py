"""walker9's two integrators on whole walks: the Rosenbrock-W step against RK4 (the reference).

Bounds stated in ``exo_plant.models.walker9_kernel`` and docs/models/walker9.md (measured
2026-12-23, the Rosenbrock step at its default 0.25 ms: over one gait cycle against RK4 with 5
substeps, at most 6.4e-3 rad and 0.42 rad/s under the periodic LQR, 1.2e-2 rad and 0.41 rad/s
under PD, which is RK4's own error: against a converged RK4 at 20 substeps the Rosenbrock step
is within 1.2e-4 rad under the LQR and 4.3e-4 rad under PD, RK4 at 5 substeps within 6.4e-3
and 1.2e-2 rad).
"""

from __future__ import annotations

import numpy as np
import pytest

from exo_controllers.config import ControllerConfig
from exo_plant.config import PlantConfig
from exo_sim.walker9_batch import simulate_walkers


def _walk(law: str, integrator: str, substeps: int = 0) -> tuple[np.ndarray, np.ndarray, int]:
    """One gait cycle (1.14 s) from the reference's start, exact sensors; (q, qd, rows).

    On the compiled loop (``simulate_walkers``, equal to ``simulate`` to round-off for either
    integrator: ``exo_sim/test/test_walker9_batch.py``), so that RK4 at 20 substeps is quick.
    """
    plant = PlantConfig(
        model="walker9",
        duration_s=1.14,
        sensor_noise_std_rad=0.0,
        integrator=integrator,
        substeps=substeps,
    )
    ctrl = ControllerConfig.of(controller=law, model="walker9")
    (run,) = simulate_walkers([plant], [ctrl], [()])
    assert run.fallen_ns is None and run.diverged_ns is None
    return run.q, run.qd, len(run.t_ns)


@pytest.mark.parametrize("law", ["periodic_lqr", "pd"])
def test_a_gait_cycle_with_the_rosenbrock_step_stays_within_its_bounds_of_rk4(law: str) -> None:
    """Stated bounds: 0.02 rad and 1.0 rad/s (velocities differ most at heel strike) of RK4
    at 5 substeps over one cycle, and no further from a converged RK4 (20 substeps) in
    positions than RK4 at 5 substeps is."""
    q_rk4, qd_rk4, rows = _walk(law, "rk4")
    q_ros, qd_ros, rows_ros = _walk(law, "rosenbrock")
    q_fine, _, _ = _walk(law, "rk4", 20)
    assert rows == rows_ros == 1141
    assert np.abs(q_ros - q_rk4).max() < 0.02
    assert np.abs(qd_ros - qd_rk4).max() < 1.0
    assert np.abs(q_ros - q_fine).max() <= np.abs(q_rk4 - q_fine).max()


def _pushed(integrator: str, substeps: int) -> tuple[np.ndarray, float]:
    """The golden ``step`` case (``exo sim --perturbation step``: 50 N forward from 0.1 s),
    one gait cycle; the RMS tracking error per coordinate and the peak combined power, W."""
    from exo_plant.perturbation import PerturbationConfig, schedule

    plant = PlantConfig(
        model="walker9", duration_s=1.14, integrator=integrator, substeps=substeps,
        sensor_noise_std_rad=0.0,
    )  # fmt: skip
    ctrl = ControllerConfig.of(controller="periodic_lqr", model="walker9")
    force = schedule(PerturbationConfig(kind="step"), 1.14)
    (run,) = simulate_walkers([plant], [ctrl], [force])
    assert run.fallen_ns is None
    rates = run.qd[1:, 3:]  # the power of the torque held over each period, at its end
    power = np.abs((run.effort_applied[1:, 3:] * rates).sum(axis=1)).max()
    return np.sqrt(np.mean((run.q - run.q_ref) ** 2, axis=0)), float(power)


def test_a_hard_push_at_the_default_substeps_follows_the_converged_walk() -> None:
    """The pushed walk thrashes (RMS errors up to 1 rad) and amplifies any error: at 0.5 ms the
    Rosenbrock step takes another branch (RMS errors 94 % off), at its default 0.25 ms it is
    within 0.7 % of RK4 at 20 substeps, RK4 at 5 within 12.6 % (measured 2026-12-23)."""
    converged, converged_power = _pushed("rk4", 20)
    assert converged.max() > 0.5
    default, power = _pushed("rosenbrock", 0)
    assert np.abs(default - converged).max() <= 0.03 * converged.max()
    assert power == pytest.approx(converged_power, rel=0.05)
