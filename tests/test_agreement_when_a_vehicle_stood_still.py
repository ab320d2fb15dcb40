"""The bench's summary metrics against the simulation's, vehicle by vehicle
(``acceptance.agreement``): a follower that never engaged stands still on the bench, its
successor's ||a_i||/||a_i-1|| does not exist there, and the run fails saying so instead of
the check failing on lists of unequal length (a VM-stage run overloaded at 6x did)."""

from __future__ import annotations

from types import SimpleNamespace

import pytest

from cacc.metrics import Ratio, RunMetrics, VehicleMetrics
from cacc_hil.report import acceptance


def metrics(l2: list[float], ratios: dict[int, float]) -> RunMetrics:
    return RunMetrics("paper-5", "predictor", 30.0,
                      [VehicleMetrics(i, x, 0.0) for i, x in enumerate(l2)], [],
                      [Ratio(i, r) for i, r in ratios.items()], {})


SIM = metrics([0.0, 1.225, 1.0, 0.9, 0.8], {2: 0.793, 3: 0.805, 4: 0.881})


@pytest.mark.parametrize(("bench", "problems"), [
    (SIM, []),  # the same: nothing to say
    (metrics([0.0, 1.226, 1.0, 0.9, 0.8], {2: 0.793, 3: 0.805, 4: 0.881}), []),  # in bound
    (metrics([0.0, 1.225, 1.0, 0.9, 0.8], {2: 0.793, 3: 0.805, 4: 0.891}),
     ["||a_4||/||a_3||: bench 0.8910, simulation 0.8810 (bound 0.005)"]),
    # vehicle 2 never engaged (the 6x VM run): no ratio for vehicle 3 on the bench
    (metrics([0.0, 36.5, 4.47, 36.2, 35.1], {2: 0.0, 4: 0.895}),
     ["||a_3||/||a_2||: bench none, simulation 0.8050 (its predecessor stood still in one "
      "of them)",
      "||e_1||_2: bench 36.5000, simulation 1.2250 (bound 0.005)",
      "||e_2||_2: bench 4.4700, simulation 1.0000 (bound 0.005)",
      "||e_3||_2: bench 36.2000, simulation 0.9000 (bound 0.005)",
      "||e_4||_2: bench 35.1000, simulation 0.8000 (bound 0.005)",
      "||a_2||/||a_1||: bench 0.0000, simulation 0.7930 (bound 0.005)",
      "||a_4||/||a_3||: bench 0.8950, simulation 0.8810 (bound 0.005)"]),
])
def test_the_metrics_are_compared_vehicle_by_vehicle(bench, problems):
    report = SimpleNamespace(agreement=[], metrics=bench, simulation_metrics=SIM, setpoints={})
    assert acceptance.agreement(report) == problems  # type: ignore[arg-type]
