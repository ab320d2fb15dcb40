"""The VM's code-cache watch: qemu's ``info jit`` read, flushes counted, a real monitor asked."""

from __future__ import annotations

import shutil
import subprocess
import time

import pytest

from cacc_hil.platform.jitwatch import JitSample, JitWatch, parse, summary
from cacc_hil.suites import vm

# what qemu 7.2 answers, cut to the lines read (the rest of the answer stays in)
ANSWER = """info jit
Translation buffer state:
gen code size       {used}/536866816
TB count            {tbs}
TB avg target size  18 max=2243 bytes
cross page TB count 924 (0%)

Statistics:
TB flush count      {flushes}
TB invalidate count 21386
(qemu) """


@pytest.mark.parametrize(("text", "expected"), [
    (ANSWER.format(used=0, tbs=0, flushes=0), (0, 0, 0)),
    (ANSWER.format(used=301958656, tbs=968924, flushes=0), (968924, 0, 301958656)),
    (ANSWER.format(used=24117248, tbs=79205, flushes=1), (79205, 1, 24117248)),
    ("info jit\nunknown command: 'info jit'\n(qemu) ", None),  # another emulator
    ("", None),
])
def test_an_answer_gives_the_translations_and_flushes(text, expected):
    got = parse(text, 7.0)
    if expected is None:
        assert got is None
    else:
        assert got is not None
        assert (got.translations, got.flushes, got.code_bytes) == expected
        assert got.buffer_bytes == 536866816 and got.wall == 7.0


def _sample(wall: float, tbs: int, flushes: int) -> JitSample:
    return JitSample(wall, tbs, flushes, tbs * 300, 1 << 29)


@pytest.mark.parametrize(("counts", "flushes", "when"), [
    ([(100, 0), (900_000, 0), (1_200_000, 0)], 0, []),
    ([(100, 0), (968_924, 0), (79_205, 1), (115_677, 1)], 1, [3.0]),
    ([(5, 2), (6, 2)], 2, []),  # flushed before the first answer: counted, not timed
])
def test_the_summary_counts_flushes_and_when_they_were_first_seen(counts, flushes, when):
    doc = summary([_sample(float(i + 1), t, f) for i, (t, f) in enumerate(counts)])
    assert doc.flushes == flushes and doc.flushed_by_wall == when
    assert doc.peak_translations == max(t for t, _ in counts)


def test_no_answer_is_no_count():
    doc = summary([], unanswered=4)
    assert doc.flushes is None and doc.unanswered == 4


@pytest.mark.skipif(shutil.which("qemu-system-x86_64") is None,
                    reason="qemu-system-x86_64 not installed (apt-get install qemu-system-x86)")
def test_a_running_qemu_answers_the_watch(tmp_path):
    sock = tmp_path / "m.sock"
    qemu = subprocess.Popen(["qemu-system-x86_64", "-machine", "none", "-accel", "tcg",
                             "-display", "none", "-serial", "none", "-monitor",
                             f"unix:{sock},server,nowait"], stdin=subprocess.DEVNULL)
    try:
        watch = JitWatch(sock, period=0.2).start()
        end = time.monotonic() + 20.0
        while len(watch.samples) < 2 and time.monotonic() < end:
            time.sleep(0.1)
        doc = watch.stop()
    finally:
        qemu.kill()
        qemu.wait()
    assert doc.answers >= 2 and doc.flushes == 0, doc
    assert doc.last is not None and doc.last.buffer_bytes > 0


def test_the_vm_opens_the_monitor_and_fixes_the_guests_layout(tmp_path):
    if vm.kernel()[0] is None or vm._bin("vng") is None:
        pytest.skip("no VM tooling here")
    sock = tmp_path / "m.sock"
    args = vm.command(tmp_path, monitor=sock)
    opts = next(a for a in args if a.startswith("--qemu-opts="))
    assert f"tb-size={vm.TB_SIZE}" in opts and f"-monitor unix:{sock},server,nowait" in opts
    assert "echo 0 > /proc/sys/kernel/randomize_va_space;" in args[-1]
    assert "-monitor" not in " ".join(vm.command(tmp_path))
