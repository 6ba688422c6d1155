"""walker9 in a batch: the closed-form dynamics against Pinocchio, batched runs against single."""

from __future__ import annotations

import numpy as np
import pytest

from exo_controllers.config import ControllerConfig
from exo_core.errors import EngineError
from exo_plant.config import PlantConfig
from exo_plant.models.walker9 import Walker9Model
from exo_plant.models.walker9_batch import Walker9Batch
from exo_plant.perturbation import PerturbationConfig, schedule
from exo_plant.references.walker9 import Walker9Reference
from exo_sim.headless import simulate
from exo_sim.walker9_batch import simulate_walkers


def test_closed_form_equals_pinocchio_with_contact_passive_and_hip_force() -> None:
    model = Walker9Model()
    rng = np.random.default_rng(0)
    s = Walker9Reference(1).sample_many(np.linspace(0.0, 1.1, 30))
    q = s.q + rng.normal(0.0, 0.05, s.q.shape)
    qd = s.qd + rng.normal(0.0, 0.3, s.qd.shape)
    q[:5, 1] -= 0.05  # deeper in the ground
    u = rng.normal(0.0, 50.0, (30, 6))
    f = rng.normal(0.0, 20.0, 30)
    expected = np.array([model.acceleration(q[i], qd[i], u[i], f[i]) for i in range(30)])
    got = Walker9Batch(model.params).acceleration(q, qd, u, f)
    assert np.abs(got - expected).max() <= 1e-12 * np.abs(expected).max()
    free = model.with_options(passive=False, contact=False)
    expected = np.array([free.acceleration(q[i], qd[i], u[i], 0.0) for i in range(30)])
    got = Walker9Batch(model.params, passive=False, contact=False).acceleration(
        q, qd, u, np.zeros(30)
    )
    assert np.abs(got - expected).max() <= 1e-12 * np.abs(expected).max()


@pytest.mark.parametrize("integrator", ["rk4", "rosenbrock"])
def test_the_compiled_loop_equals_the_plant_for_either_integrator(integrator: str) -> None:
    """The compiled loop and ``PlantCore`` take one step definition (``walker9_kernel``'s
    ``step_in_place`` for the Rosenbrock step; Pinocchio's RK4 and the kernel's to 1e-14 for
    RK4)."""
    plant = PlantConfig(
        model="walker9", duration_s=0.5, seed=3, sensor_noise_std_rad=0.0, integrator=integrator
    )
    ctrl = ControllerConfig.of(controller="periodic_lqr", model="walker9")
    force = schedule(PerturbationConfig(kind="type2", seed=1, type2_max_n=30.0), 0.5)
    (got,) = simulate_walkers([plant], [ctrl], [force])
    want = simulate(plant, ctrl, hip_forces=force)
    assert got.t_ns.tolist() == want.t_ns.tolist()
    assert np.abs(got.q[:50] - want.q[:50]).max() < 1e-12
    assert np.abs(got.q - want.q).max() < 1e-6
    assert np.abs(got.command[:-1] - want.command[:-1]).max() < 1e-4


def test_batched_runs_equal_single_runs_including_a_fall() -> None:
    """Equal to rounding at first; the walk then amplifies round-off (contact events: 1e-16 at
    50 ms, ~1e-10 at 0.1 s, ~1e-5 m at 0.6 s, measured), as any reordering of the arithmetic
    would. The runs, their falls and their commands stay the same to that size."""
    plants, controllers, forces = [], [], []
    cases = [
        ("periodic_lqr", 1.0, PerturbationConfig(kind="type2", seed=1, type2_max_n=30.0)),
        ("pd", 1.0, PerturbationConfig(kind="type1", seed=2, growth_n_per_s=200.0)),
        ("pd", 0.0, PerturbationConfig(kind="step", force_n=600.0, start_s=0.05)),  # default PD
        ("periodic_lqr", 100.0, PerturbationConfig(kind="none")),
    ]
    for i, (name, ratio, pert) in enumerate(cases):
        plant = PlantConfig(model="walker9", duration_s=0.6, seed=i, sensor_noise_std_rad=0.0)
        plants.append(plant)  # seeded initial offsets differ
        controllers.append(ControllerConfig.of(controller=name, model="walker9", qr_ratio=ratio))
        forces.append(schedule(pert, 0.6))
    batch = simulate_walkers(plants, controllers, forces)
    for plant, ctrl, force, got in zip(plants, controllers, forces, batch, strict=True):
        want = simulate(plant, ctrl, hip_forces=force)
        assert got.fallen_ns == want.fallen_ns
        assert got.t_ns.tolist() == want.t_ns.tolist()
        assert np.abs(got.q[:50] - want.q[:50]).max() < 1e-12
        assert np.abs(got.q - want.q).max() < 1e-3
        assert np.abs(got.effort_applied - want.effort_applied).max() < 1.0  # N m, of ~100
        assert np.array_equal(np.isnan(got.command), np.isnan(want.command))
    assert batch[2].fallen_ns is not None  # the shove topples it; the others go on


def test_batch_refuses_what_it_cannot_run() -> None:
    plant = PlantConfig(model="walker9", duration_s=0.01)
    lqr = ControllerConfig.of(controller="periodic_lqr", model="walker9")
    with pytest.raises(EngineError, match="exact sensors"):
        simulate_walkers([plant], [lqr], [[]])
    plant = PlantConfig(model="walker9", duration_s=0.01, sensor_noise_std_rad=0.0)
    with pytest.raises(EngineError, match="share 'duration_s'"):
        other = PlantConfig(model="walker9", duration_s=0.02, sensor_noise_std_rad=0.0)
        simulate_walkers([plant, other], [lqr, lqr], [[], []])
    with pytest.raises(EngineError, match="one controller"):
        simulate_walkers([plant], [], [])
