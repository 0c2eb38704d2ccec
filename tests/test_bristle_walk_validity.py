"""The bristle robot's walking numbers as the reproduction and the docs report them: run inside the
engine's time-step and stance validity, marked outside the model where the small-deflection bound is
exceeded, the same under another BLAS kernel and XLA ISA, and the docs' table from the same code path
as ``softbot reproduce bristle-robot`` (softbot.studies.papers.bristle_walk.speed_curve)."""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from softbot.studies.papers.reproduce.bristle_robot import _judged, outside

DOCS = Path(__file__).resolve().parents[1] / "docs" / "bristle_robot.md"
CHECK = [17.0, 22.5, 28.0]  # Hz: below, at and above the peak


@pytest.fixture(scope="module")
def table_curve(bristle_walk_computed):
    # the reproduction's and the docs' curve: on/off 0.25 N, steel pair, 5-30 Hz every 0.5 Hz (the session's one
    # run of it: bw.computed's "onoff" is speed_curve("onoff", bw.AMPLITUDE, check_peak=True))
    return bristle_walk_computed["onoff"]


def test_table_settings_resolve_the_modes_and_the_stance(table_curve) -> None:
    # the time step resolves the top retained mode at 5 Hz, the stance holds, every gait is steady;
    # what remains is the small-deflection bound, and the rows built on it say so and give no verdict
    assert not set(table_curve["flags"]) & {"modes_unresolved", "stance_slips", "not_steady", "contact_unresolved",
                                            "not_converged"}
    assert abs(table_curve["dt_sensitivity"][int(np.argmax(table_curve["speed_m_s"]))]) < 0.10  # the peak, checked
    assert set(table_curve["flags"]) <= {"deflection_not_small"}
    if table_curve["peak_flags"]:
        note = outside(table_curve["peak_flags"])
        assert note.startswith("OUTSIDE THE MODEL: deflection_not_small") and "(limit 0.5)" in note
        assert _judged(table_curve["peak_flags"], True) == (" (not judged)", None)
    # a periodic stick-slip / hopping gait: no cycle-to-cycle scatter
    assert np.all(table_curve["speed_spread_m_s"] <= 0.01 * np.abs(table_curve["speed_m_s"]) + 1e-6)


def _docs_row(label: str) -> list[str]:
    for line in DOCS.read_text().splitlines():
        if line.startswith("|") and label in line:
            return [c.strip().strip("*") for c in line.strip("|").split("|")]
    raise AssertionError(f"no row {label!r} in {DOCS.name}")


def test_docs_walking_numbers_are_the_reproductions(table_curve) -> None:
    cells = _docs_row("walk, steel (repr.), on/off 0.25 N")
    num = [float(re.match(r"[-+]?\d+(\.\d+)?", c.strip("*")).group()) for c in cells[1:4]]
    f = table_curve["freq_hz"]
    k23 = int(np.argmin(np.abs(f - 23.0)))
    assert num[0] == table_curve["peak_freq_hz"]
    assert num[1] == pytest.approx(100 * table_curve["peak_speed_m_s"], abs=0.01)  # written to 0.01 cm/s
    assert num[2] == pytest.approx(100 * table_curve["speed_m_s"][k23], abs=0.01)


def test_speeds_hold_under_another_blas_kernel_and_isa(table_curve) -> None:
    env = dict(os.environ, OPENBLAS_CORETYPE="Prescott", XLA_FLAGS="--xla_cpu_max_isa=AVX", JAX_PLATFORMS="cpu")
    n = int(table_curve["steps_per_cycle"])  # the table's step, so only the arithmetic differs
    code = ("import json, softbot; from softbot.studies.papers import bristle_walk as bw; "
            f"print(json.dumps([g.speed for g in bw.speeds(bw.robot(), {CHECK!r}, steps={n})]))")
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr[-2000:]
    other = np.array(json.loads(out.stdout.strip().splitlines()[-1]))
    here = np.array([table_curve["speed_m_s"][int(np.argmin(np.abs(table_curve["freq_hz"] - f)))] for f in CHECK])
    assert other == pytest.approx(here, rel=0.10)
