"""Figures: the only module that imports matplotlib."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from .sim import SimResult


def _label(i: int) -> str:
    return "leader (0)" if i == 0 else f"vehicle {i}"


def _platoon_axes(axes: Sequence[plt.Axes], r: SimResult, title: str,
                  overlay: SimResult | None = None, overlay_name: str = "") -> None:
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for i in r.ids:
        c = colors[i % len(colors)]
        axes[0].plot(r.t, r.a[:, i], color=c, label=_label(i), lw=1.2)
        axes[1].plot(r.t, r.v[:, i], color=c, label=_label(i), lw=1.2)
        if i > 0:
            axes[2].plot(r.t, r.s[:, i], color=c, label=_label(i), lw=1.2)
        if overlay is not None:
            axes[0].plot(overlay.t, overlay.a[:, i], color=c, ls="--", lw=0.9)
            axes[1].plot(overlay.t, overlay.v[:, i], color=c, ls="--", lw=0.9)
            if i > 0:
                axes[2].plot(overlay.t, overlay.s[:, i], color=c, ls="--", lw=0.9)
    axes[0].set_title(title)
    axes[0].set_ylabel("acceleration a_i [m/s²]")
    axes[1].set_ylabel("speed v_i [m/s]")
    axes[2].set_ylabel("spacing s_i [m]")
    axes[2].set_xlabel("time t [s]")
    for ax in axes:
        ax.grid(True, alpha=0.3)
    axes[1].legend(loc="best", fontsize=8)
    if overlay is not None:
        axes[0].plot([], [], color="k", ls="--", lw=0.9, label=overlay_name)
        axes[0].legend(loc="best", fontsize=8)


def platoon_figure(r: SimResult, path: Path, title: str | None = None,
                   overlay: SimResult | None = None, overlay_name: str = "",
                   target_changes: Sequence[tuple[float, int, int, int]] = ()) -> Path:
    """``target_changes``: (t, vehicle, old ID, new ID) of the in-lane targets, marked on
    every axis and named on the spacing's, whose line is then the gap to that target."""
    fig, axes = plt.subplots(3, 1, figsize=(8, 9), sharex=True)
    _platoon_axes(axes, r, title or f"{r.scenario.name}: {r.controller} controller",
                  overlay, overlay_name)
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for t, i, old, new in target_changes:
        for ax in axes:
            ax.axvline(t, color=colors[i % len(colors)], ls=":", lw=1.0)
        axes[2].annotate(f"vehicle {i}: target {old} → {new}", (t, 0.97),
                         xycoords=("data", "axes fraction"), rotation=90, va="top",
                         ha="right", fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def fig4(pred: SimResult, nominal: SimResult, path: Path) -> Path:
    fig, axes = plt.subplots(3, 2, figsize=(13, 9), sharex=True)
    _platoon_axes(axes[:, 0], pred, "predictor-based CACC (CLD), (8)")
    _platoon_axes(axes[:, 1], nominal, "nominal law (CLN), no delay compensation")
    for row in range(3):
        lo = min(axes[row, 0].get_ylim()[0], axes[row, 1].get_ylim()[0])
        hi = max(axes[row, 0].get_ylim()[1], axes[row, 1].get_ylim()[1])
        axes[row, 0].set_ylim(lo, hi)
        axes[row, 1].set_ylim(lo, hi)
    fig.suptitle("Fig. 4: five vehicles of Table 2, leader at 9 m/s, followers at 10 m/s")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def fig2(alpha: np.ndarray, b: np.ndarray, sup: np.ndarray, marker: tuple[float, float],
         delta: np.ndarray, sup_delta: np.ndarray, delta_now: float, path: Path) -> Path:
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(8, 10))
    mesh = top.pcolormesh(b, alpha, sup, shading="auto", cmap="viridis", vmin=1.0, vmax=1.5)
    fig.colorbar(mesh, ax=top, label="sup_ω |G_1(e^{jωTs})| (colour clipped to [1, 1.5])")
    top.contour(b, alpha, sup, levels=[1.0 + 1e-9], colors="red", linewidths=1.5)
    top.plot([marker[1]], [marker[0]], "w*", ms=12, label="Table 2 (α_1, b_1)")
    top.set_xlabel("b_1")
    top.set_ylabel("α_1")
    top.set_title("Fig. 2 (top): string stability region, red line: sup |G_1| = 1")
    top.legend(loc="upper right")
    bottom.semilogy(delta, sup_delta, lw=1.5)
    bottom.axhline(1.0, color="red", ls="--", lw=1, label="sup |G_1| = 1")
    bottom.axvline(delta_now, color="gray", ls=":", label=f"Table 2: D_1 - D_0 = {delta_now:g} s")
    bottom.set_xlabel("D_1 - D_0 [s]")
    bottom.set_ylabel("sup_ω |G_1(e^{jωTs})|")
    bottom.set_title("Fig. 2 (bottom): against the delay difference")
    bottom.grid(True, alpha=0.3)
    bottom.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def fig3(ts: np.ndarray, rho: np.ndarray, limit: float, path: Path) -> Path:
    fig, ax = plt.subplots(figsize=(8, 5))
    ax.plot(ts, rho, lw=1.5, label="max |eig| of (Magnitude), vehicle 1")
    ax.axhline(1.0, color="red", ls="--", lw=1, label="unit circle")
    ax.axvline(limit, color="gray", ls=":", label=f"Ts limit = {limit:.3f} s")
    ax.set_xlabel("sampling period Ts [s]")
    ax.set_ylabel("spectral radius")
    ax.set_title("Fig. 3: vehicle stability against Ts")
    ax.grid(True, alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def identification_figure(fit: Any, path: Path) -> Path:
    """The IMU's acceleration beside the identified model's (``cacc.identification.Fit``), and
    the residual."""
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(10, 6), sharex=True,
                                      gridspec_kw={"height_ratios": [3, 1]})
    top.plot(fit.t, fit.measured, lw=0.8, label="measured (IMU)")
    top.plot(fit.t, fit.modelled, lw=1.0, ls="--",
             label=f"model: D = {fit.delay:.3f} s, tau = {fit.tau:.3f} s, K = {fit.gain:.3f}")
    top.set_ylabel("acceleration [m/s²]")
    top.set_title(f"identification: {fit.vaf:.1f} % of the variance accounted for")
    top.legend(loc="upper right")
    bottom.plot(fit.t, fit.measured - fit.modelled, lw=0.6, color="grey")
    bottom.set_ylabel("residual [m/s²]")
    bottom.set_xlabel("time [s]")
    for ax in (top, bottom):
        ax.grid(True, alpha=0.3)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def tune_figure(r: Any, cfg: Any, out: Path) -> Path:
    """Fig. 2 for one vehicle (``cacc.tuning.Tuning``): each (alpha, b) coloured by its delay
    margin at the recommended c, the recommended and the config's gains marked."""
    import numpy as np

    k = int(np.argmin(np.abs(r.grid_c - r.best.c)))
    m = r.margins[k].astype(float) * cfg.ts
    m[r.margins[k] < 0] = np.nan
    fig, ax = plt.subplots(figsize=(8, 6))
    mesh = ax.pcolormesh(r.grid_b, r.grid_alpha, m, shading="nearest", cmap="viridis")
    fig.colorbar(mesh, ax=ax, label="delay margin ±ε [s] (lag ±20 %)")
    ax.plot(r.best.b, r.best.alpha, "r*", ms=14,
            label=f"recommended: α {r.best.alpha:g}, b {r.best.b:g}, c {r.best.c:g}")
    ax.plot(r.given.b, r.given.alpha, "wo", ms=8, mec="k",
            label=f"config: α {r.given.alpha:g}, b {r.given.b:g}, c {r.given.c:g}")
    ax.set_xlabel("b")
    ax.set_ylabel("α")
    ax.set_title(f"vehicle {cfg.vehicle_id}: string stable (exact, D_c) and settling; "
                 f"c = {r.grid_c[k]:g}; blank: neither")
    ax.legend(loc="upper right")
    out.mkdir(parents=True, exist_ok=True)
    path = out / f"tune_vehicle{cfg.vehicle_id}.png"
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
