"""The real-SocketCAN stage where the host kernel has no AF_CAN: a small VM.

virtme-ng boots Debian's ``linux-image-amd64`` (which ships vcan.ko) with qemu over the
host's own filesystem, read-only except the output folder, so the project and its venv run
inside unchanged. KVM hangs on the machines this was built on; qemu's TCG emulation works
but runs Python about ten times slower than the host, so the stage runs the bench in slow
motion (``TIME_SCALES``), which keeps the loop's discrete-time behaviour and every
functional check, and loosens only real-time margins. It runs paper-5 and experiment-2 on
the sedan profile (``VM_SCENARIOS``); ``--scenario experiment-2`` adds the default profile's.

    python -m cacc_hil.suites.vm --out DIR  # boots, runs the vcan stage, returns its code

Each scenario first measures the guest's CPUs (``cacc_hil.platform.pace``) and runs slower still
when they are slower than the reference: beside a busy process they ran 1.6x slower.

The guest leaves decoding the captures to the host (``--defer-captures``): the checks
are the same, run on the files the guest wrote, at the host's speed.

While the guest runs, the host asks qemu's monitor what its code cache did
(``cacc_hil.platform.jitwatch``) and records it in ``stage.json`` (``emulator``), with the folders
the guest read through a cached mount of the host's files (``host_files``, see
``cached_dirs``).
"""

from __future__ import annotations

import argparse
import dataclasses
import glob
import os
import shlex
import shutil
import subprocess
import sys
import sysconfig
import tempfile
from collections.abc import Collection
from pathlib import Path

import cacc
import caccd
from cacc import records
from cacc.errors import RecordError
from cacc_hil.platform.jitwatch import JitSummary, JitWatch
from cacc_hil.suites.stage_record import Emulator, Stage
from cacc_hil.suites.vcan_stage import SOFTIRQ_FIFO, finish_captures

# Inside the TCG guest: wall seconds per scenario second, per scenario, on an idle host. A
# guest whose CPUs are all busy makes every slip the bench's own load (its daemons miss
# ticks and fall back); these keep them about half busy: paper-5's four daemons at 12x,
# experiment-2's one daemon at 6x gives the same load. The measurements: docs/socketcan.md.
# experiment-2 on the sedan profile runs its one daemon on three channels, the HIL encodes
# the car's frames with their checksums
TIME_SCALES = {"paper-5": 12.0, "experiment-2": 6.0, "experiment-2@sedan": 8.0}
# What the guest runs unless asked (--scenario): each scenario costs it minutes of TCG, and
# these two cover both profiles and both scenarios on kernel SocketCAN. paper-5 sends the
# default profile's frames, four daemons on four channels; experiment-2@sedan the car's own
# frames and checksums on three channels of one daemon. experiment-2 on the default profile
# adds no frame, channel or check of the kernel's that these two lack (about 3 min of the
# stage); its acceptance checks run on the relay bench (tests/test_bench_e2e.py), and
# natively, where a scenario costs its real time, the stage runs all three
VM_SCENARIOS = ("paper-5", "experiment-2@sedan")
# A busy host runs the guest's CPUs slower (the bench's work took 1.6x as long beside one
# busy process), which a fixed scale cannot absorb. So each scenario measures the guest's
# CPUs first (cacc_hil.platform.pace: loop rounds per second from due to done, a worker
# woken every 20 ms on each vCPU; a loop that only spins misses what waking costs a vCPU)
# and stretches its scale by PACE_REFERENCE / rate when they are slower. A probe a few
# seconds long can catch a shared host in a generous moment: the scale it gives is a floor.
PACE_REFERENCE = 700.0  # loop rounds/s per vCPU, due to done, of an idle host's guest
# runs of a scenario: a second only when the first had a platform stall (a vCPU the freeze
# probe saw stop), or an overload after which the guest's CPUs measure well slower than
# before (pace.SLOWED) and ask for a larger scale (pace.run_paced): once, at that scale;
# else the stage fails
ATTEMPTS = 2
MAX_TIME_SCALE = 40.0  # both scenarios then take ~35 min, paper-5 twice ~50: BOOT_TIMEOUT holds
MEMORY = "2G"
CPUS = 2
# MiB of translated code qemu keeps (cacc_hil.platform.jitwatch). At 512 the buffer filled once a
# stage, about a million translations in, around paper-5's start: qemu then throws every
# translation away and every process translates its code again, which is what one CI
# run's failure looked like (9.6 s into paper-5 every bench process's CPU time doubled at
# once). With the guest's address space layout fixed (see command) a stage makes about
# 540,000, 13 % of this buffer, which is address space reserved on the host and filled
# only as translations are made
TB_SIZE = 2048
QEMU_OPTS = f"-accel tcg,thread=multi,tb-size={TB_SIZE}"  # one host thread per vCPU
# virtme-ng's root is the host's over 9p without a cache: every stat, open and read of an
# import is a round trip to qemu, and one `import caccd.app` took 21-25 s of the guest's
# wall time, 8 s of it on its CPUs (431 modules). A second read-only export of the host's
# root under this tag, mounted with cache=loose and bound over the Python runtime and the
# project's sources, lets the guest keep their metadata and pages: 7.7 s. Nothing there
# changes while the stage runs; the output folder stays on its own mount
HOST_CACHE_TAG = "hostcache"
HOST_CACHE_MOUNT = "/run/hostcache"  # in the guest
SYSTEM_PREFIXES = ("/", "/usr")  # bound only in part: the guest's init overlays /usr/lib...
HOST_FILES = "host_files.txt"  # in the output folder: what the guest bound, or why not
BOOT_TIMEOUT = 3600.0  # s for the whole VM run: boot, imports under TCG, both scenarios
REPO = Path(__file__).resolve().parents[2]


def _bin(name: str) -> str | None:
    here = Path(sys.executable).parent / name  # the venv's console scripts
    return str(here) if here.exists() else shutil.which(name)


def kernel() -> tuple[str | None, str]:
    """A bootable kernel image whose modules include vcan, or why there is none."""
    for image in sorted(glob.glob("/boot/vmlinuz-*"), reverse=True):
        release = Path(image).name.removeprefix("vmlinuz-")
        if glob.glob(f"/lib/modules/{release}/kernel/drivers/net/can/vcan.ko*") \
                and os.access(image, os.R_OK):
            return image, ""
    return None, "no /boot/vmlinuz-* with vcan.ko (apt-get install linux-image-amd64)"


def unavailable() -> str | None:
    """Why the VM stage cannot run on this machine, or None when it can."""
    missing = []
    for tool, pkg in (("vng", "pip install virtme-ng"), ("qemu-system-x86_64",
                                                         "apt-get install qemu-system-x86"),
                      ("busybox", "apt-get install busybox-static"),
                      ("candump", "apt-get install can-utils")):
        if _bin(tool) is None:
            missing.append(f"{tool} ({pkg})")
    image, why = kernel()
    if image is None:
        missing.append(why)
    return ("missing: " + "; ".join(missing)) if missing else None


def cached_dirs(out: Path) -> list[Path]:
    """The folders the guest reads through the cached mount: the interpreter's prefix and
    the venv's (only their library folders where a prefix is the system's own, whose
    overlays the guest's init made), and the project's source roots; less any that holds
    the output folder (a bind over it would hide that folder's own mount) or lies inside
    another."""
    paths = sysconfig.get_paths()
    prefixes = {Path(sys.base_prefix), Path(sys.prefix)}
    roots = sorted({d.resolve() for d in (
        *(p for p in prefixes if str(p) not in SYSTEM_PREFIXES),
        *(Path(paths[k]) for k in ("stdlib", "platstdlib", "purelib", "platlib")),
        Path(cacc.__file__).parents[1], Path(caccd.__file__).parents[1],
        Path(__file__).parents[1])})
    out = out.resolve()
    keep = [d for d in roots if d != out and d not in out.parents]
    return [d for d in keep if not any(o in d.parents for o in keep)]


def host_cache_script(out: Path) -> str:
    """Guest shell: mount the cached export and bind it over ``cached_dirs``; either way a
    line in ``out/HOST_FILES`` says what was done, and the stage runs on."""
    dirs = " ".join(shlex.quote(str(d)) for d in cached_dirs(out))
    note = shlex.quote(str(out / HOST_FILES))
    return (f"if mkdir -p {HOST_CACHE_MOUNT} && mount -t 9p -o ro,trans=virtio,"
            f"version=9p2000.L,cache=loose,msize=524288 {HOST_CACHE_TAG} {HOST_CACHE_MOUNT}"
            f"; then for d in {dirs}; do mount --bind \"{HOST_CACHE_MOUNT}$d\" \"$d\" "
            f"&& echo \"bound $d\" >> {note} || echo \"not bound $d\" >> {note}; done; "
            f"else echo 'not mounted' >> {note}; fi")


def scales_for(names: Collection[str] = VM_SCENARIOS,
               every: float | None = None) -> dict[str, float]:
    """The time scale of each of ``names`` (default: what the guest runs unless asked), in
    TIME_SCALES' order: its base scale, or ``every`` for each."""
    return {n: k if every is None else every for n, k in TIME_SCALES.items() if n in names}


def command(out: Path, scales: dict[str, float] | None = None,
            pace_reference: float | None = PACE_REFERENCE,
            monitor: Path | None = None) -> list[str]:
    image, why = kernel()
    if image is None:
        raise RuntimeError(why)
    vng = _bin("vng")
    assert vng is not None
    each = " ".join(f"--scenario {n} --scale {n}={k:g}"
                    for n, k in (scales or scales_for()).items())
    inner = (f"cd {REPO} && {sys.executable} -m cacc_hil.suites.vcan_stage --out {out} {each} "
             f"--short --attempts {ATTEMPTS} --softirq-fifo {SOFTIRQ_FIFO} --defer-captures")
    if pace_reference is not None:
        inner += f" --pace-reference {pace_reference:g} --max-time-scale {MAX_TIME_SCALE:g}"
    # the guest sees the host's files read-only: matplotlib's cache goes to the guest's /tmp
    inner = f"export MPLCONFIGDIR=/tmp/mpl; {inner}"
    # TCG finds a translation by the code's virtual address: with the guest's address
    # space layout randomised, each process maps Python and its libraries elsewhere and
    # translates them all again, the same pages
    inner = f"echo 0 > /proc/sys/kernel/randomize_va_space; {inner}"
    if os.environ.get("PYTHONPATH"):  # e.g. a source tree other than the editable install
        inner = f"export PYTHONPATH={os.environ['PYTHONPATH']}; {inner}"
    if os.environ.get("CACC_VM_TOP"):  # what the guest's CPUs were busy with, every 10 s
        inner = f"(top -b -d 10 > {out}/top.txt &); {inner}"
    # first of all: whatever the guest runs before the mount reads the host's files uncached
    inner = f"{host_cache_script(out)}; {inner}"
    opts = (f"{QEMU_OPTS} -virtfs local,path=/,mount_tag={HOST_CACHE_TAG},"
            "security_model=none,readonly=on,multidevs=remap")
    if monitor is not None:
        opts += f" -monitor unix:{monitor},server,nowait"
    return [vng, "--run", image, "--disable-kvm", "--force-9p", "--user", "root",
            "-m", MEMORY, "--cpus", str(CPUS), f"--qemu-opts={opts}",
            "--rwdir", str(out), "--exec", inner]


def run(out: Path, scales: dict[str, float] | None = None, timeout: float = BOOT_TIMEOUT,
        pace_reference: float | None = PACE_REFERENCE) -> subprocess.CompletedProcess[str]:
    out.mkdir(parents=True, exist_ok=True)
    # an earlier stage's verdict must not stand in for this one's if the guest writes none
    (out / "stage.json").unlink(missing_ok=True)
    (out / HOST_FILES).unlink(missing_ok=True)
    # vng runs virtme-run and friends by name: the venv's bin must be on PATH
    env = dict(os.environ, PATH=f"{Path(sys.executable).parent}:{os.environ.get('PATH', '')}")
    # the monitor's socket in a short folder of its own: a Unix socket's path has 107 bytes
    with tempfile.TemporaryDirectory(prefix="cacc-vm-") as sock_dir:
        monitor = Path(sock_dir) / "monitor.sock"
        watch = JitWatch(monitor).start()
        try:
            done = subprocess.run(command(out.resolve(), scales, pace_reference, monitor),
                                  env=env, capture_output=True, text=True, timeout=timeout,
                                  stdin=subprocess.DEVNULL)
        finally:
            jit = watch.stop()
    if not (out / "stage.json").exists():
        return done
    # the capture checks the guest left to us; the stage's code is the worse of the two
    code, summary = finish_captures(out)
    record_emulator(out / "stage.json", jit)
    return subprocess.CompletedProcess(
        done.args, done.returncode or code,
        f"{done.stdout}\ncaptures checked on the host:\n{summary}\n{jit_line(jit)}\n",
        done.stderr)


def record_emulator(path: Path, jit: JitSummary) -> None:
    note = path.parent / HOST_FILES
    stage = records.read(Stage, path)
    records.write(dataclasses.replace(stage, emulator=Emulator(
        TB_SIZE, jit, note.read_text().splitlines() if note.exists() else ["no record"])), path)


def jit_line(jit: JitSummary) -> str:
    if jit.flushes is None:
        return "emulator code cache: the qemu monitor never answered"
    return (f"emulator code cache ({TB_SIZE} MiB): {jit.flushes} flush(es), at most "
            f"{jit.peak_translations} translations, {jit.peak_buffer_share or 0:.0%} of it "
            f"used ({jit.answers} answers)")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m cacc_hil.suites.vm", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", required=True, type=Path)
    ap.add_argument("--time-scale", type=float, metavar="K",
                    help="wall seconds per scenario second on CPUs at the reference rate, "
                    "every scenario (default: " + ", ".join(
                        f"{n} {k:g}" for n, k in TIME_SCALES.items()) + ")")
    ap.add_argument("--fixed-scale", action="store_true",
                    help="run at --time-scale whatever the guest's CPUs measure")
    ap.add_argument("--scenario", action="append", choices=list(TIME_SCALES),
                    help=f"only these (default: {', '.join(VM_SCENARIOS)})")
    args = ap.parse_args(argv)
    why = unavailable()
    if why:
        print(f"cacc_hil.suites.vm: cannot run the VM stage: {why}", file=sys.stderr)
        return 2
    scales = scales_for(args.scenario or VM_SCENARIOS, args.time_scale)
    try:
        done = run(args.out, scales,
                   pace_reference=None if args.fixed_scale else PACE_REFERENCE)
    except RecordError as err:  # the guest ran another version of the stage
        print(f"cacc_hil.suites.vm: {err}", file=sys.stderr)
        return 2
    sys.stdout.write(done.stdout[-4000:])
    sys.stderr.write(done.stderr[-4000:])
    return done.returncode


if __name__ == "__main__":
    sys.exit(main())
