"""softbot reproduce piezo-crawler on the walking engine: the prototype Table 1 states (60 mm / 30 deg),
its body thickness identified from the stated 240 Hz resonance, each stated number judged against its
tolerance only where the engine's flags are clean; the rows softbot misses are strict xfails with the
reason in numbers; the rows hold under another BLAS kernel and XLA instruction set."""

from __future__ import annotations

import importlib.util
import json
import math
import os
import subprocess
import sys

import pytest

import softbot  # noqa: F401
from softbot.interfaces.cli import main as cli_main
from softbot.studies.papers import crawler_identify as ci
from softbot.studies.papers.reproduce import piezo_crawler as rep

IDENT = "identified: body thickness (free symmetric mode at the stated 240 Hz resonance)"
PEAK = "speed peak of the prototype at 120 V (the identification's fact)"
SPEED = "speed of the prototype at 120 V, 240 Hz"
THRESHOLD = "threshold voltage (prototype, 240 Hz)"
FASTEST_V = "voltage of the fastest walk (prototype, 240 Hz)"
STEP = "mean step per cycle, Fig. 9 (prototype, 120 V, 240 Hz)"
SPIKES = "spike-angle order (fastest first)"
LEGS = "leg-angle trend: speed falls as the angle grows (per leg length)"


@pytest.fixture(scope="module")
def rows(crawler_rows):
    return crawler_rows


def test_the_prototype_is_the_one_design_that_fits_table_1():
    assert ci.designs_fitting_table1() == [(60, 30)]
    x, y = ci.overall_size_mm(60, 30)
    assert x == pytest.approx(203.92, abs=0.01) and y == pytest.approx(30.0, abs=1e-9)


def test_the_identified_thickness_puts_the_peak_mode_at_240_hz_and_is_labelled(rows):
    t = ci.identified_thickness()
    assert 1.0 < t < 2.0 and abs(ci.peak_mode_hz(t) - 240.0) < 0.5
    assert ci.peak_mode_hz(2.0) > 300.0  # the old 2 mm reading put it at 344 Hz
    r = rows[IDENT]
    assert r.softbot == pytest.approx(t) and r.tolerance == "identified" and "identified" in r.note


def test_the_speed_peak_of_the_identified_prototype_is_its_stated_resonance(rows):
    """The curve has a second peak near 530 Hz whose height ties with 240 Hz's within two standard errors
    (108.2 ± 3.5 against 100.2 ± 4.8 mm/s on this machine; under unoptimised AVX code 110.6 ± 3.1 against
    124.2 ± 8.3): 240 Hz is the peak or one of the peaks the row names as tied, and a tie gives no verdict."""
    r = rows[PEAK]
    assert any(abs(f - 240.0) <= 10.0 for f in (r.softbot, *r.alternatives)), r.note  # the grid is 10 Hz
    if r.alternatives:
        assert r.within is None and "ties with it" in r.note


@pytest.mark.xfail(strict=True, reason="the damping meant to be identified from the 40 V threshold cannot set it "
                   "in this model: below the threshold the feet stick, the feet-held mode (~165 Hz) lies below "
                   "240 Hz, and the 30 deg stance sits at its friction limit; at 30 V the step is 5-7.5 um per "
                   "cycle for loss factors 0.3-0.04")
def test_no_net_motion_at_30_v_and_motion_at_50_v(rows):
    r = rows[THRESHOLD]
    assert r.softbot is not None and r.softbot > 30.0 and r.within


def test_spike_order_is_judged_only_inside_the_model(rows):
    r = rows[SPIKES]
    assert r.within is True or (r.within is None and "outside the model" in r.note)


def test_the_papers_speed_and_step_are_unreconciled(rows):
    r = rows["the paper's speed as a step per cycle (178.68 mm/s / 240 Hz)"]
    assert r.softbot == pytest.approx(178.68 / 240 * 1e3) and r.within is False
    assert "not proven contradictory" in r.note


def test_a_row_outside_the_model_gives_no_verdict(rows):
    for r in rows.values():
        if "outside the model" in r.note:
            assert r.within is None, r.quantity


def test_within_is_computed_not_asserted(rows):
    for r in rows.values():
        if r.within is None or r.paper is None or r.softbot is None or not r.tolerance.startswith("±"):
            continue
        tol = r.tolerance[1:].strip()
        limit = float(tol[:-1]) / 100 * abs(r.paper) if tol.endswith("%") else float(tol.split()[0])
        assert r.within == (abs(r.softbot - r.paper) <= limit + 1e-12), r.quantity


def test_cli_reproduce_json(monkeypatch, capsys, rows):
    monkeypatch.setattr(rep, "run", lambda: list(rows.values()))  # the session's one run of the rows
    present = [c for c in cli_main.COMMANDS if importlib.util.find_spec(f"softbot.interfaces.cli.{c}")]
    monkeypatch.setattr(cli_main, "COMMANDS", present)
    assert cli_main.main(["reproduce", "piezo-crawler", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["study"] == "piezo-crawler" and len(out["rows"]) == 9
    assert any(r["tolerance"] == "identified" for r in out["rows"])
    # a Result like every command's answer: converged row by row, every row's flags once at the head
    assert out["method"].startswith("reproduction") and out["converged"] == [
        not any(f["name"].endswith("not_converged") for f in r["flags"]) for r in out["rows"]]
    names = {f["name"] for r in out["rows"] for f in r["flags"]}
    assert {f["name"] for f in out["flags"]} == names and len(out["flags"]) <= sum(len(r["flags"]) for r in out["rows"])
    from softbot.results import Result
    from softbot.studies.papers.reproduce import Reproduction

    answer = Reproduction("piezo-crawler", tuple(rows.values()))
    ds = answer.to_dataset()
    assert isinstance(answer, Result) and list(ds["quantity"].values) == [r["quantity"] for r in out["rows"]]
    assert all("units" in ds[k].attrs for k in ds.variables) and ds.attrs["study"] == "piezo-crawler"


NUMERIC = (PEAK, SPEED, THRESHOLD, FASTEST_V, STEP)


def test_rows_agree_under_another_blas_kernel_and_xla_isa(rows):
    """The numeric rows, recomputed in a process with OPENBLAS_CORETYPE=Prescott and AVX-only XLA code
    (other round-off: a chaotic gait takes another trajectory), agree within 10 % or within three of the
    standard errors they state (a gait's mean over 100 cycles is a statistic: at 240 Hz, 120 V four
    arithmetics gave 108.2, 100.2, 113.4 and 110.6 mm/s, each ± 3.1-4.2, so 10 % alone would fail one pair
    in a few by chance), or their verdicts are both withheld (outside the model). All of them are the
    prototype's rows (the spike and leg rows are an order and a count), so the other process computes only
    those: a third of the reproduction."""
    env = {**os.environ, "OPENBLAS_CORETYPE": "Prescott", "XLA_FLAGS": "--xla_cpu_max_isa=AVX"}
    code = ("import json; from softbot.studies.papers.reproduce import piezo_crawler as rep; "
            "print(json.dumps({r.quantity: [r.softbot, r.within, r.uncertainty, r.alternatives] "
            "for r in rep.prototype_rows()}))")
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=1200)
    assert out.returncode == 0, out.stderr[-2000:]
    other = json.loads(out.stdout.strip().splitlines()[-1])
    assert rows[SPEED].uncertainty is not None and rows[STEP].uncertainty is not None  # the gait rows state it
    for q in NUMERIC:
        a, (b, within_b, u_b, alt_b) = rows[q].softbot, other[q]
        if a is None or b is None:
            assert a == b, q
            continue
        u = 3.0 * math.hypot(rows[q].uncertainty or 0.0, u_b or 0.0)
        # a curve's peak may sit on either of two peaks that tie within their spread (the row names them)
        pairs = [(x, y) for x in (a, *rows[q].alternatives) for y in (b, *alt_b)]
        assert any(abs(x - y) <= max(0.10 * max(abs(x), abs(y)), u) + 1e-12 for x, y in pairs), (q, a, b, u)
        assert (rows[q].within is None) == (within_b is None), q
