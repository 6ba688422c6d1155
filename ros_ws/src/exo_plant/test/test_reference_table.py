"""The reference table past the reference's end: the end's values, made once, for every model."""

from __future__ import annotations

import numpy as np
import pytest

from exo_core.units import NS_PER_S
from exo_plant.models import make_model
from exo_plant.references.factory import make_reference
from exo_plant.references.table import ReferenceTable


@pytest.mark.parametrize(
    ("name", "phases"), [("ssp4", 1), ("ssp4", 3), ("leg7", 1), ("walker9", 2), ("prosthesis3", 1)]
)
def test_past_the_end_every_time_gives_the_ends_values_made_once(name: str, phases: int) -> None:
    model = make_model(name)
    reference = make_reference(model, phases)
    table = ReferenceTable(model, reference, 1e-3)
    end_ns = int(np.ceil(reference.duration_s * NS_PER_S))
    for t_ns in (end_ns + 10**5, end_ns + 10**6, end_ns + 10**12):  # past the grid too
        q0, qd0, u0 = table.at(t_ns)
        # What evaluating at that very time gives (the reference clamps into its span).
        want = ReferenceTable(model, reference)._evaluate(t_ns / NS_PER_S)
        for got, w in zip((q0, qd0, table.acc_at(t_ns), u0), (*want[:3], want[3]), strict=True):
            assert np.array_equal(got, w)
    assert table._end is not None and not table._cache  # one entry past the end, no others
