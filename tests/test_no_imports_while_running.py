"""Once the daemon ticks, nothing is imported any more: an import on the tick path stalls
the tick that first takes it (numpy 2 loads numpy.ma lazily when np.percentile first runs:
23 ms natively, about 0.6 s in the test VM, where all four daemons missed 5 ticks at the
first statistics refresh and went to SAFE_STOP)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

# the daemon's real tick (bench/tick.py): inputs decoded, engaged in CACC from tick 6, the
# statistics refreshed every 100 ticks, the summary line logged at tick 1000
CODE = """
import sys
sys.path.insert(0, "bench")
from tick import _daemon_tick
with _daemon_tick() as (step, _):
    step(0)
    before = set(sys.modules)
    for k in range(1, 1101):
        step(k)
    new = sorted(set(sys.modules) - before)
assert not new, new
"""


def test_the_tick_path_imports_nothing():
    done = subprocess.run([sys.executable, "-c", CODE], cwd=ROOT, capture_output=True,
                          text=True)
    assert done.returncode == 0, done.stderr[-2000:]
