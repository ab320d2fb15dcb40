"""Run every benchmark, print one table against the targets, write JSON and BENCHMARKS.md.

    python bench/run_all.py        (make bench)

Each figure is measured against its baseline in the same run; the machine is described at
the top of the table. Takes about eight minutes on two cores.
"""

from __future__ import annotations

import json
import os
import platform
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
RESULTS = HERE / "results"
TABLE_ONLY = "--table-only" in sys.argv  # rebuild the table from bench/results/*.json


def run(script: str, *args: str) -> dict[str, Any]:
    RESULTS.mkdir(exist_ok=True)
    out = RESULTS / f"{Path(script).stem}.json"
    if TABLE_ONLY:
        return json.loads(out.read_text())
    print(f"== {script} {' '.join(args)}", flush=True)
    subprocess.run([sys.executable, str(HERE / script), *args, "--json", str(out)], check=True)
    return json.loads(out.read_text())


def cpu_model() -> str:
    for line in Path("/proc/cpuinfo").read_text().splitlines():
        if line.startswith("model name"):
            return line.split(":", 1)[1].strip()
    return platform.processor() or platform.machine()


def main() -> None:
    t0 = time.monotonic()
    step = run("step.py")
    tick = run("tick.py")
    foot = run("footprint.py", "--seconds", "60")
    off = run("offline.py")
    scale = run("scale.py", "--sizes", "1,2,3,4,6", "--seconds", "15")
    fifo_busy = [r for r in tick["rows"] if r.get("fifo") is True and r["load"] == "2 busy"]
    tfd = next((r for r in fifo_busy if r["mechanism"] == "timerfd"), None)
    sleep = next((r for r in fifo_busy if r["mechanism"] == "asyncio.sleep"), None)
    # the longest N such that every platoon up to it ran with zero missed ticks
    first_bad = next((r for r in scale["rows"] if "failed" in r or r["missed_ticks"]), None)
    zero = [r["followers"] for r in scale["rows"]
            if first_bad is None or r["followers"] < first_bad["followers"]]
    rows = [
        ("Predictor step: naive eq. (8) / precomputed gains",
         f"{step['speedup_naive_over_precomputed']:.0f}x", ">= 100x"),
        ("Gain dot products alone", f"{step['precomputed_dot_us']:.1f} us", "a few us"),
        ("Whole tick, 100 Hz, p50 / p99 / max",
         f"{step['tick_100hz_p50_us']:.0f} / {step['tick_100hz_p99_us']:.0f} / "
         f"{step['tick_100hz_max_us']:.0f} us", "p99 < 200 us"),
    ]
    if "tick_100hz_dma0_p99_us" in step:
        rows.append(("Whole tick, 100 Hz, cpu_dma_latency = 0",
                     f"{step['tick_100hz_dma0_p50_us']:.0f} / {step['tick_100hz_dma0_p99_us']:.0f}"
                     f" / {step['tick_100hz_dma0_max_us']:.0f} us", "p99 < 200 us"))
    b2b = [step[f"tick_back_to_back_{k}_us"] for k in ("p50", "p99", "max")]
    rows.append(("Whole tick, back to back", " / ".join(f"{x:.0f}" for x in b2b) + " us",
                 "p99 < 200 us"))
    if tfd and sleep and "late_p50_ms" in tfd:
        rows += [
            ("Wake lateness, timerfd, SCHED_FIFO + 2 busy, p50/p99/p99.9/max",
             f"{tfd['late_p50_ms']:.3f} / {tfd['late_p99_ms']:.3f} / {tfd['late_p999_ms']:.3f} / "
             f"{tfd['late_max_ms']:.2f} ms, {tfd['missed']} missed in {tfd['ticks']}",
             "p99 <= 0.3, p99.9 <= 1 ms, 0 missed"),
            ("  same, plain asyncio.sleep loop",
             f"{sleep['late_p50_ms']:.3f} / {sleep['late_p99_ms']:.3f} / "
             f"{sleep['late_p999_ms']:.3f} / {sleep['late_max_ms']:.2f} ms, "
             f"{sleep['missed']} missed", "baseline"),
        ]
    rows += [
        ("Daemon CPU share of one core at 100 Hz (remote bus)",
         f"{foot['cpu_share_percent']:.1f} %", "<= 5 %"),
        ("Daemon RSS, start -> end of 60 s", f"{foot['rss_first_mib']:.1f} -> "
         f"{foot['rss_last_mib']:.1f} MiB", "no growth"),
        ("Input latency: radar frame -> tick using it, p50 / p99",
         f"{foot['input_age_p50_ms']:.2f} / {foot['input_age_p99_ms']:.2f} ms", "-"),
        ("Tick wake-up -> setpoint handed to the bus, p50 / p99",
         f"{foot['setpoint_latency_p50_ms']:.2f} / {foot['setpoint_latency_p99_ms']:.2f} ms",
         "-"),
        ("Simulator, paper-5", f"{off['simulator_paper5_times_real_time']:.0f}x real time",
         ">= 200x"),
        ("Fig. 2 sweep vs python-control", f"{off['fig2_sweep_speedup_vs_python_control']:.0f}x"
         f" faster ({off['fig2_sweep_wall_s']:.2f} s vs "
         f"{off['fig2_sweep_python_control_wall_s']:.1f} s)", ">= 50x"),
        ("  agreement (s-form / printed z-form)",
         f"{off['fig2_sweep_max_abs_diff_s_form']:.1e} / "
         f"{off['fig2_sweep_max_abs_diff_printed_z_form']:.1e}", "1e-9"),
        ("Longest platoon in real time with zero missed ticks",
         f"{max(zero) if zero else 0} followers"
         + (f"; at {first_bad['followers']}: " + (first_bad.get('failed') or
            f"{first_bad['missed_ticks']} missed, HIL overran "
            f"{100 * first_bad['hil_overruns'] / first_bad['hil_steps']:.0f} % of its 1 ms steps, "
            f"CPU {first_bad['cpu_percent_of_machine']:.0f} %") if first_bad else ""), "-"),
    ]
    machine = (f"{cpu_model()}, {os.cpu_count()} cores, {platform.system()} "
               f"{platform.release()}, Python {platform.python_version()}")
    width = max(len(r[0]) for r in rows)
    print(f"\nmachine: {machine}\n")
    for name, value, target in rows:
        print(f"{name:<{width}}  {value:<48}  target: {target}")
    took = "" if TABLE_ONLY else f" in {(time.monotonic() - t0) / 60:.1f} minutes"
    lines = ["# Benchmarks", "", f"Produced by `make bench` (`python bench/run_all.py`){took} "
             f"on: {machine}.", "",
             "| figure | measured | target |", "| --- | --- | --- |"]
    lines += [f"| {n.strip()} | {v} | {t} |" for n, v, t in rows]
    lines += ["", "Per-benchmark JSON is in `bench/results/` (not committed).",
              "The scale table:", "", "```"]
    lines += [json.dumps(r) for r in scale["rows"]] + ["```", ""]
    (ROOT / "BENCHMARKS.md").write_text("\n".join(lines))
    (RESULTS / "latest.json").write_text(json.dumps({"machine": machine, "rows": [
        {"figure": n.strip(), "measured": v, "target": t} for n, v, t in rows]}, indent=2))


if __name__ == "__main__":
    main()
