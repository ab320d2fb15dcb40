"""The deployment stage: the units under a real systemd, installed from the built wheel by
the README's own commands, in a small VM.

    python -m cacc_hil.suites.deploy_stage --out DIR   # boots, installs, checks; its code

The host's own root cannot boot systemd as init here: on the machines this was built on it
holds ``/.dockerenv``, so the guest's systemd takes itself for a container (it ignores the
kernel command line, and its getty never runs the stage), and its boot-time tmpfiles would
walk the host's ``/tmp`` over 9p. So the guest gets a root of its own: a minimal Debian
(``mmdebstrap``, the same release as the host, with systemd, Python, can-utils and
iproute2), cached as a tarball in ``ROOT_CACHE`` and made afresh into an ext4 disk image
for every run (``mkfs.ext4 -d``, no mount needed), which virtme-ng boots with the host's
kernel (it ships vcan.ko) and ``--systemd``. A disk, not a 9p export of a folder: over 9p
every file operation is a round trip to qemu, and creating the venv alone took 4 minutes
under TCG, on the disk 56 s.

Into that root the stage puts

* the wheel built from this checkout (``python -m build``, as ``make dist``) and its
  dependencies (``pip download``), with a ``pip.conf`` pointing pip at them: the guest has
  no network;
* ``install.sh``: the shell block of ``docs/deployment.md``, taken from the file at every
  run, so the commands the README quotes are the ones run;
* a drop-in for ``can-up@``: a vcan has no bitrate, so it is only set up; and one for
  ``caccd@``, which runs every instance in slow motion (``--time-scale``) as the HIL beside
  it, since TCG runs Python about ten times slower;
* ``install-several-buses.sh``: the document's second block, the sedan profile's car on
  ``can0``-``can2`` with its checksum plug-in (whose wheel is built beside the project's);
* ``stage.sh``, which the guest runs once systemd is up: it creates ``can0``-``can2``
  (vcan), starts ``candump -L any``, runs ``install.sh`` as root, then
  ``cacc_hil.suites.deploy_checks`` from the installed wheel, which runs the second block
  and checks the sedan's daemon after vehicle 1's.

The guest syncs and powers off; the host reads the guest's ``/root/stage`` out of the
image (``debugfs rdump``) into ``DIR/stage``: the verdict ``deploy.json``, the install log,
the capture, the HIL's record, the security table. The image is removed.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

from cacc_hil.suites import vm
from cacc_hil.suites.deploy_checks import TIME_SCALE

REPO = Path(__file__).resolve().parents[3]
DEPLOYMENT_DOC = REPO / "docs" / "deployment.md"
SUITE = "bookworm"  # Debian 12, the host's release: its Python runs the host's wheels
MIRROR = "http://deb.debian.org/debian"
PACKAGES = ("apt", "sudo", "systemd", "systemd-sysv", "udev", "dbus", "kmod", "iproute2",
            "can-utils", "python3", "python3-venv")
ROOT_CACHE = Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache")) / "predictor-cacc"
GUEST_OUT = "root/stage"  # in the guest's root: what the guest leaves for the host
IMAGE_SIZE = "3G"  # the root disk: 260 MB of Debian, 400 MB of venv and wheels, the logs
WHEELHOUSE = "root/wheelhouse"
INSTALL_HEADING = "# Deployment"  # docs/deployment.md: the install, vehicle 1 on can0
SEVERAL_BUSES_HEADING = "## A car on several buses"  # then the sedan on can0-can2
PLUGINS = (REPO / "plugins" / "cacc-checksum-sedan",)  # the sedan's checksum, its own wheel
BOOT_TIMEOUT = 1200.0  # s: boot ~35 s, the install ~2 min under TCG, the checks ~2 min
BUILD_TIMEOUT = 900.0  # s: mmdebstrap, the wheel, its dependencies from the index
MEMORY = "2G"
CAN_UP_VCAN = """\
# the deployment stage's vcan: no bitrate, no bus-off recovery, only up
[Service]
ExecStart=
ExecStart=/sbin/ip link set %i up
"""
CACCD_SLOW_MOTION = f"""\
# the deployment stage's TCG guest runs Python ~10x slower: the daemon in slow motion, as
# the HIL (cacc_hil.suites.deploy_checks.TIME_SCALE); its watchdog pings scale with it
[Service]
ExecStart=
ExecStart=/opt/predictor-cacc/bin/caccd --config /etc/cacc/%i.yaml --time-scale {TIME_SCALE:g}
"""
STAGE_SH = """\
#!/bin/sh
# what the guest runs once systemd is up
out=/{out}
mkdir -p "$out"
modprobe vcan
for i in can0 can1 can2; do ip link add dev $i type vcan && ip link set up $i; done
# on any: a socket bound to can0 ends with ENETDOWN when can-up@ takes it down and up
(candump -L any > "$out/candump.log" 2>&1 &)  # every bus, each line with its name
sleep 0.5
# virtme-ng's init binds its own files over these; systemd-sysusers must replace them
# and a tmpfs over /var/log, which hides the journal journald writes on the disk
for f in /etc/passwd /etc/group /etc/shadow /etc/gshadow /var/log; do
    if mountpoint -q "$f"; then umount "$f"; fi
done
cd /{wheelhouse} && bash -x /root/install.sh > "$out/install.log" 2>&1
echo $? > "$out/install.rc"
[ "$(cat "$out/install.rc")" = 0 ] || exit 1
/opt/predictor-cacc/bin/python -m cacc_hil.suites.deploy_checks --out "$out" \\
    --capture "$out/candump.log" --several-buses /root/install-several-buses.sh \\
    > "$out/checks.log" 2>&1
echo $? > "$out/checks.rc"
sync  # the guest powers off without unmounting: what is not on the disk is lost
"""


def unavailable() -> str | None:
    """Why the stage cannot run here, or None."""
    why = vm.unavailable()
    missing = [] if why is None else [why]
    for tool, pkg in (("mmdebstrap", "mmdebstrap"), ("mkfs.ext4", "e2fsprogs"),
                      ("debugfs", "e2fsprogs")):
        if shutil.which(tool) is None:
            missing.append(f"missing: {tool} (apt-get install {pkg})")
    return "; ".join(missing) or None


def install_script(doc: str, heading: str = INSTALL_HEADING) -> str:
    """The first ``sh`` block after ``heading`` in docs/deployment.md, as a script."""
    m = re.search(rf"^{re.escape(heading)}$.*?^```sh\n(.*?)^```$", doc, re.S | re.M)
    if m is None:
        raise ValueError(f"docs/deployment.md: no ```sh block after '{heading}'")
    # each traced command with its time: the install's figures come from this log
    return "#!/bin/bash\nset -euo pipefail\nPS4='+ $(date +%s.%N) '\n" + m.group(1)


def root_tarball() -> Path:
    """The cached guest root, made with mmdebstrap the first time (about 30 s)."""
    key = hashlib.sha256(f"{SUITE} {MIRROR} {' '.join(PACKAGES)}".encode()).hexdigest()[:12]
    tar = ROOT_CACHE / f"deploy-root-{SUITE}-{key}.tar"
    if not tar.exists():
        ROOT_CACHE.mkdir(parents=True, exist_ok=True)
        part = tar.with_name(f"part-{tar.name}")  # mmdebstrap picks the format by suffix
        subprocess.run(["mmdebstrap", "--variant=essential", f"--include={','.join(PACKAGES)}",
                        SUITE, str(part), MIRROR], check=True, capture_output=True,
                       timeout=BUILD_TIMEOUT)
        part.rename(tar)
    return tar


def wheelhouse(into: Path) -> Path:
    """The wheel of this checkout and every wheel it needs, in ``into``."""
    into.mkdir(parents=True, exist_ok=True)
    for source in (REPO, *PLUGINS):
        subprocess.run([sys.executable, "-m", "build", "--wheel", "--outdir", str(into),
                        str(source)], check=True, capture_output=True, timeout=BUILD_TIMEOUT)
    (wheel,) = into.glob("predictor_cacc-*.whl")
    subprocess.run([sys.executable, "-m", "pip", "download", "--quiet", "--dest", str(into),
                    "--only-binary", ":all:", str(wheel)], check=True, capture_output=True,
                   timeout=BUILD_TIMEOUT)
    return wheel


def prepare_image(image: Path) -> None:
    """The guest's root disk: the cached Debian, the wheels, the install script, the
    drop-in and the stage's script."""
    root = image.with_name("root")
    shutil.rmtree(root, ignore_errors=True)
    root.mkdir(parents=True)
    try:
        # tar keeps the owners, modes and device nodes; we are root
        subprocess.run(["tar", "-C", str(root), "-xf", str(root_tarball())], check=True,
                       capture_output=True, timeout=BUILD_TIMEOUT)
        fill_root(root)
        subprocess.run(["mkfs.ext4", "-q", "-F", "-L", "cacc-root", "-d", str(root),
                        str(image), IMAGE_SIZE], check=True, capture_output=True,
                       timeout=BUILD_TIMEOUT)
    finally:
        shutil.rmtree(root, ignore_errors=True)


def fill_root(root: Path) -> None:
    wheelhouse(root / WHEELHOUSE)
    (root / "etc/pip.conf").write_text(
        f"[global]\nno-index = true\nfind-links = /{WHEELHOUSE}\n")
    doc = DEPLOYMENT_DOC.read_text()
    (root / "root/install.sh").write_text(install_script(doc))
    (root / "root/install-several-buses.sh").write_text(
        install_script(doc, SEVERAL_BUSES_HEADING))
    for unit, name, text in (("can-up@", "vcan.conf", CAN_UP_VCAN),
                             ("caccd@", "slow-motion.conf", CACCD_SLOW_MOTION)):
        dropin = root / f"etc/systemd/system/{unit}.service.d"
        dropin.mkdir(parents=True)
        (dropin / name).write_text(text)
    stage = root / "root/stage.sh"
    stage.write_text(STAGE_SH.format(out=GUEST_OUT, wheelhouse=WHEELHOUSE))
    stage.chmod(0o755)


def command(image: Path) -> list[str]:
    kernel, why = vm.kernel()
    if kernel is None:
        raise RuntimeError(why)
    vng = vm._bin("vng")
    assert vng is not None
    return [vng, "--run", kernel, "--root-disk", str(image), "--root-fstype", "ext4", "--rw",
            "--systemd", "--disable-kvm", "-m", MEMORY, "--cpus", str(vm.CPUS),
            f"--qemu-opts={vm.QEMU_OPTS}", "--exec", "/root/stage.sh"]


def run(out: Path, timeout: float = BOOT_TIMEOUT) -> subprocess.CompletedProcess[str]:
    """Boot, install, check; ``out/stage/deploy.json`` holds the verdict when the guest got
    that far, and the return code is 0 only when every check passed."""
    out.mkdir(parents=True, exist_ok=True)
    shutil.rmtree(out / "stage", ignore_errors=True)  # no earlier verdict stands in
    image = out / "root.img"
    prepare_image(image)
    env = dict(os.environ, PATH=f"{Path(sys.executable).parent}:{os.environ.get('PATH', '')}")
    try:
        done = subprocess.run(command(image), env=env, capture_output=True, text=True,
                              timeout=timeout, stdin=subprocess.DEVNULL)
        (out / "console.log").write_text(done.stdout + done.stderr)
        subprocess.run(["debugfs", "-R", f"rdump /{GUEST_OUT} {out}", str(image)],
                       check=True, capture_output=True, timeout=120)
    finally:
        image.unlink(missing_ok=True)
    code = 0 if _passed(out) else 1
    return subprocess.CompletedProcess(done.args, code, done.stdout, done.stderr)


def _passed(out: Path) -> bool:
    path = out / "stage" / "deploy.json"
    if not path.exists():
        return False
    return all(c["ok"] for c in json.loads(path.read_text())["checks"])


def summary(out: Path) -> str:
    path = out / "stage" / "deploy.json"
    if not path.exists():
        log = out / "stage" / "install.log"
        tail = log.read_text().splitlines()[-15:] if log.exists() else ["no install log"]
        return "the guest wrote no verdict; install.log ends:\n" + "\n".join(tail)
    doc = json.loads(path.read_text())
    return "\n".join(f"{'ok  ' if c['ok'] else 'FAIL'} {c['name']}: {c['detail']}"
                     for c in doc["checks"]) + f"\n({doc['seconds']} s of checks)"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m cacc_hil.suites.deploy_stage",
                                 description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", required=True, type=Path)
    args = ap.parse_args(argv)
    why = unavailable()
    if why:
        print(f"cacc_hil.suites.deploy_stage: cannot run: {why}", file=sys.stderr)
        return 2
    try:
        done = run(args.out)
    except (subprocess.SubprocessError, OSError, ValueError) as err:
        print(f"cacc_hil.suites.deploy_stage: {err}", file=sys.stderr)
        return 2
    print(summary(args.out))
    return done.returncode


if __name__ == "__main__":
    sys.exit(main())
