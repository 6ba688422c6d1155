"""The PID gain tables are the stated sizing rule's values (exo_controllers.sizing)."""

from __future__ import annotations

import pytest

from exo_controllers.settings import PID_DEFAULTS, PID_LEG7_PAPER_LOAD, PidGains
from exo_controllers.sizing import pid_gains_by_rule, two_digits
from exo_plant.models.leg7 import Leg7Model
from exo_plant.references.leg7 import Leg7Reference, paper_load


@pytest.mark.parametrize(
    ("reference", "table"),
    [(Leg7Reference(), PID_DEFAULTS["leg7"]), (paper_load(), PID_LEG7_PAPER_LOAD)],
    ids=["out_and_back", "paper_load"],
)
def test_leg7s_pid_tables_are_the_rule_on_their_movement(
    reference: Leg7Reference, table: PidGains
) -> None:
    kp, ki, kd = pid_gains_by_rule(Leg7Model(), reference)
    for got, want in ((kp, table.kp), (ki, table.ki), (kd, table.kd)):
        assert two_digits(got) == pytest.approx(want, rel=0.03)  # 2 digits, the last rounded
