"""The daemon's start-up gate: is a vehicle's configuration vehicle- and string-stable?

It serves both string-stability tests, the exact one on the sampled loop
(``cacc.exact``) and the paper's Tustin test of Appendix A (``cacc.stability``), and the
Magnitude matrix's spectral radius; neither test module imports the other's judge.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

from .config import VehicleConfig
from .exact import Loop, sup_exact
from .stability import STRING_TOLERANCE, PairParams, spectral_radius, sup_gain, ts_limit

# The gate's rule for the exact test. The exact |G| of a loop with a V2V delay rises above 1
# by a hair at low frequency (vehicle 1 of Table 2: 1 + 5e-5 at 0.075 rad/s, an 84 s
# period), where the paper's Tustin test, which leaves D_c out, reads exactly 1. A peak of
# 1 + 1e-3 amplifies a disturbance by at most 10 % over 100 vehicles: the gate allows it,
# and the report says by how much the sup exceeds 1.
EXACT_STRING_TOLERANCE = 1e-3


@dataclass(frozen=True)
class StabilityReport:
    spectral_radius: float
    ts: float
    ts_limit: float | None  # None: not computed (the daemon's gate skips it)
    sup_gain: float  # by ``method``
    peak_omega: float
    fallback_spectral_radius: float
    vehicle_stable: bool
    string_stable: bool
    method: str = "tustin"  # "exact": the sampled loop with D_c; "tustin": Appendix A
    tolerance: float = STRING_TOLERANCE  # sup |G| <= 1 + tolerance passes
    tustin_sup_gain: float | None = None  # the paper's figure beside the exact one

    @property
    def stable(self) -> bool:
        return self.vehicle_stable and self.string_stable

    def as_dict(self) -> dict[str, Any]:
        return asdict(self)


def assess(cfg: VehicleConfig, with_ts_limit: bool = True,
           method: str = "exact") -> StabilityReport:
    """Is this vehicle's configuration vehicle- and string-stable? The daemon's start-up gate.

    ``method="exact"`` judges string stability on the sampled loop as the daemon runs it
    (true hold, D_c counted; ``cacc.exact``) with EXACT_STRING_TOLERANCE; ``"tustin"`` on
    the paper's Appendix A test. The spectral radius is the Magnitude matrix's, which the
    exact loop's equals (the predictor removes the delay from the characteristic equation;
    the tests check it). The ACC fallback law must be vehicle-stable too, since the daemon
    may switch to it. The Ts limit is informative only and costs nearly all the time (the
    Magnitude matrix at a thousand Ts and a root search, ~0.4 s): the daemon leaves it out
    and the rest takes ~10 ms.
    """
    g, f = cfg.gains, cfg.fallback
    rho = float(spectral_radius(cfg.ego.tau, g.alpha, g.b, g.c, g.headway, cfg.ts))
    rho_f = float(spectral_radius(cfg.ego.tau, f.alpha, f.b, f.c, f.headway, cfg.ts))
    limit = ts_limit(cfg.ego.tau, g.alpha, g.b, g.c, g.headway) if with_ts_limit else None
    tustin, w_t = sup_gain(PairParams.of(cfg))
    if method == "exact":
        sup, w = sup_exact(Loop.of(cfg))
        tol = EXACT_STRING_TOLERANCE
    elif method == "tustin":
        sup, w, tol = tustin, w_t, STRING_TOLERANCE
    else:
        raise ValueError(f"method {method!r}: exact or tustin")
    return StabilityReport(
        spectral_radius=rho, ts=cfg.ts, ts_limit=limit, sup_gain=sup, peak_omega=w,
        fallback_spectral_radius=rho_f, vehicle_stable=bool(rho < 1.0 and rho_f < 1.0),
        string_stable=bool(sup <= 1.0 + tol), method=method, tolerance=tol,
        tustin_sup_gain=tustin,
    )
