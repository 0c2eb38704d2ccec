"""``--device cpu|gpu`` (issue 11, item 5): cpu forces JAX's CPU backend; gpu needs a CUDA device and is
refused in one line (exit 2) where JAX sees none; on a GPU the batched kernels give the CPU's results to
1e-9 relative (skipped without a device)."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

ROBOT = Path(__file__).with_name("clamped_mass_beam.toml")
SRC = str(Path(__file__).resolve().parents[1] / "src")


def _has_gpu() -> bool:
    import jax

    try:
        return bool(jax.devices("gpu"))
    except RuntimeError:
        return False


def _cli(*argv: str) -> subprocess.CompletedProcess[str]:
    env = {**os.environ, "PYTHONPATH": SRC}
    env.pop("JAX_PLATFORMS", None)
    return subprocess.run([sys.executable, "-m", "softbot.interfaces.cli.main", *argv], capture_output=True,
                          text=True, env=env, timeout=300)


def test_device_cpu_runs_on_the_cpu() -> None:
    code = ("from softbot.interfaces.cli.common import select_device\nselect_device('cpu')\n"
            "import jax, jax.numpy as jnp\nx = jnp.ones(3) * 2\n"
            "assert jax.default_backend() == 'cpu' and next(iter(x.devices())).platform == 'cpu'\n")
    env = {**os.environ, "PYTHONPATH": SRC}
    assert subprocess.run([sys.executable, "-c", code], env=env, timeout=120).returncode == 0
    r = _cli("sweep", str(ROBOT), "--over", "mass_x=20,30mm", "--device", "cpu", "--json")
    assert r.returncode == 0, r.stderr


@pytest.mark.skipif(_has_gpu(), reason="a CUDA device is present: gpu is not refused")
def test_device_gpu_is_refused_in_one_line_without_one() -> None:
    r = _cli("sweep", str(ROBOT), "--over", "mass_x=20,30mm", "--device", "gpu")
    assert r.returncode == 2
    err = [ln for ln in r.stderr.splitlines() if ln.strip()]
    assert len(err) == 1 and err[0].startswith("softbot sweep: error: --device:") and "CUDA" in err[0], err
    r = _cli("sweep", str(ROBOT), "--over", "mass_x=20,30mm", "--device", "tpu")
    assert r.returncode == 2 and "--device" in r.stderr


@pytest.mark.skipif(not _has_gpu(), reason="no CUDA device: JAX sees none")
def test_gpu_equals_cpu_to_1e9() -> None:
    import jax

    from softbot.studies.engines.table import lookup_table

    volts, loads = np.linspace(0.0, 4e3, 9), np.array([0.0, 1e-3])
    with jax.default_device(jax.devices("cpu")[0]):
        cpu = lookup_table(volts, loads, ids=[1, 20, 42, 84])
    with jax.default_device(jax.devices("gpu")[0]):
        gpu = lookup_table(volts, loads, ids=[1, 20, 42, 84])
    assert np.array_equal(cpu.valid, gpu.valid)
    np.testing.assert_allclose(gpu.theta, cpu.theta, rtol=1e-9, atol=1e-12)
