"""The bench holds /dev/cpu_dma_latency for the whole run where it may, at 0 unless told
otherwise (cyclictest's default: idle CPUs poll, so a timer wakes its process on time), and
says in the report whether it did; ``--cpu-dma-latency off`` leaves the idle states alone."""

from __future__ import annotations

import argparse
import inspect
import os
import struct
from pathlib import Path

import pytest

from cacc.cli import main as cli
from cacc.scenario import load_scenario
from cacc_hil.cli_bench import _latency
from cacc_hil.run import DMA_LATENCY_DEFAULT, BenchRun, _hold_latency, run_bench
from cacc_hil.suites.catalogue import run_catalogue
from caccd import rt


@pytest.mark.parametrize(("us", "device", "held", "note"), [
    (0, True, 0, "held"),
    (20, True, 20, "held"),
    (None, True, None, "off"),  # not asked: nothing opened
    (0, False, None, "refused (No such file or directory)"),
])
def test_the_request_is_held_and_reported(monkeypatch: pytest.MonkeyPatch, tmp_path: Path,
                                          us, device, held, note):
    dev = tmp_path / "cpu_dma_latency"
    if device:
        dev.write_bytes(b"")
    monkeypatch.setattr(rt, "DMA_LATENCY", str(dev if device else tmp_path / "no" / "dev"))
    run = BenchRun(load_scenario("paper-5"), tmp_path, "cacc-relay", ["vcan1"])
    fd = _hold_latency(run, us)
    try:
        assert (run.dma_latency, run.dma_latency_note) == (held, note)
        assert (fd is not None) == (held is not None)
        if held is not None:  # what the kernel reads: one native int, microseconds
            assert dev.read_bytes() == struct.pack("i", held)
    finally:
        if fd is not None:
            os.close(fd)


def test_every_way_in_holds_the_same_default():
    """``cacc bench`` without the option, ``run_bench`` and the fault catalogue."""
    args = cli.build_parser().parse_args(["bench", "--scenario", "paper-5", "--out", "x"])
    defaults = [args.cpu_dma_latency, inspect.signature(run_bench).parameters["dma_latency"]
                .default, inspect.signature(run_catalogue).parameters["dma_latency"].default]
    assert defaults == [DMA_LATENCY_DEFAULT] * 3 == [0] * 3


@pytest.mark.parametrize(("text", "us"), [("0", 0), ("10", 10), ("off", None)])
def test_the_cli_reads_microseconds_or_off(text, us):
    assert _latency(text) == us


@pytest.mark.parametrize("text", ["-1", "ten", "", "1.5"])
def test_the_cli_refuses_anything_else_in_one_line(tmp_path: Path,
                                                   capsys: pytest.CaptureFixture[str], text):
    with pytest.raises(argparse.ArgumentTypeError, match="microseconds"):
        _latency(text)
    with pytest.raises(SystemExit) as exit_:
        cli.main(["bench", "--scenario", "paper-5", "--out", str(tmp_path / "out"),
                  f"--cpu-dma-latency={text}"])
    assert exit_.value.code == 2
    last = capsys.readouterr().err.strip().splitlines()[-1]
    assert "--cpu-dma-latency" in last and "microseconds (0 or more) or off" in last
    assert not (tmp_path / "out").exists()  # refused before anything ran
