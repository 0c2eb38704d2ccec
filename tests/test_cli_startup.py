"""Start-up of the softbot command: help and early refusals import no compute layer; importing softbot
changes no JAX setting; ``softbot.configure()`` (which the command calls) sets float64 and the
compilation cache whether JAX is imported before or after it; softbot refuses to compute in float32.

Each check runs in a fresh interpreter, since this test process has long imported everything.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from typing import Any

import pytest

HEAVY = ("jax", "jaxlib", "pint", "numpy", "scipy", "pydantic", "xarray", "matplotlib")


def _fresh(code: str, env: dict[str, str] | None = None) -> dict:
    """Run ``code`` in a new interpreter; it leaves its findings as JSON in the variable ``out``."""
    script = f"{code}\nimport json, sys\nprint('@@' + json.dumps(out))\n"
    proc = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=120, env=env)
    assert proc.returncode == 0, proc.stderr
    line = next(s for s in proc.stdout.splitlines() if s.startswith("@@"))
    return json.loads(line[2:])


def _cli(argv: list[str]) -> dict:
    return _fresh(
        "import contextlib, io, sys\n"
        "from softbot.interfaces.cli.main import main\n"
        "err, so = io.StringIO(), io.StringIO()\n"
        "with contextlib.redirect_stderr(err), contextlib.redirect_stdout(so):\n"
        "    try:\n"
        f"        code = main({argv!r})\n"
        "    except SystemExit as e:\n"
        "        code = e.code\n"
        f"out = {{'code': code, 'stderr': err.getvalue(), 'stdout': so.getvalue(),"
        f" 'loaded': sorted({{m.split('.')[0] for m in sys.modules}} & set({list(HEAVY)!r}))}}\n"
    )


def test_import_softbot_imports_no_jax_nor_pint():
    out = _fresh("import sys, softbot\nout = sorted({m.split('.')[0] for m in sys.modules} & {'jax', 'pint'})")
    assert out == []


def test_help_imports_no_compute_layer():
    r = _cli(["--help"])
    assert r["code"] == 0
    assert "block" in r["stdout"] and "sweep" in r["stdout"]
    assert r["loaded"] == []


@pytest.mark.parametrize("command", ["block", "calibrate"])
def test_command_help_still_has_its_parameter_list(command):
    r = _cli([command, "--help"])
    assert r["code"] == 0
    text = " ".join(r["stdout"].split())
    assert ("Parameters you may --set: D (length, NiTi rod diameter)" in text) if command == "block" else (
        "Fittable: lambda2, stretch_product, E_NiTi" in text)


def test_usage_refusal_imports_no_compute_layer():
    r = _cli(["block", "--D", "0.31mm"])  # --L and --lambda1 missing
    assert r["code"] == 2
    assert "required" in r["stderr"]
    assert r["loaded"] == []


def test_unit_refusal_imports_no_jax():
    r = _cli(["block", "--D", "0.31kg", "--L", "10mm", "--lambda1", "1.5"])
    assert r["code"] == 2
    assert r["stderr"].strip() == "softbot block: error: --D: '0.31kg' is not a length (e.g. '0.31 mm')"
    assert "jax" not in r["loaded"] and "jaxlib" not in r["loaded"]  # pint reads the unit: it is loaded


def test_png_refusal_imports_no_jax():
    r = _cli(["block", "--D", "0.31mm", "--L", "10mm", "--lambda1", "1.5", "--plot", "x.jpg"])
    assert r["code"] == 2 and "must end in .png" in r["stderr"]
    assert "jax" not in r["loaded"]


def _no_x64_env(tmp_path: Any) -> dict[str, str]:
    import os

    env = {**os.environ, "SOFTBOT_JAX_CACHE": str(tmp_path / "jaxcache")}
    for name in ("JAX_ENABLE_X64", "JAX_COMPILATION_CACHE_DIR", "JAX_PERSISTENT_CACHE_MIN_COMPILE_TIME_SECS",
                 "JAX_PERSISTENT_CACHE_MIN_ENTRY_SIZE_BYTES"):
        env.pop(name, None)  # this test process's configure() set them for its children
    return env


@pytest.mark.parametrize("order", ["softbot first", "jax first"])
def test_importing_softbot_changes_no_jax_setting(order, tmp_path):
    """The library imported by a user changes nothing global: JAX keeps its float32 default and no
    import hook is left behind, whichever is imported first."""
    first, second = ("softbot", "jax") if order == "softbot first" else ("jax", "softbot")
    out = _fresh(
        f"import sys\nhooks = len(sys.meta_path)\nimport {first}\nimport {second}\nimport jax, jax.numpy as jnp\n"
        "out = {'dtype': str(jnp.zeros(2).dtype), 'x64': bool(jax.config.jax_enable_x64),"
        " 'cache': jax.config.jax_compilation_cache_dir, 'hooks': len(sys.meta_path) - hooks}",
        env=_no_x64_env(tmp_path),
    )
    assert out == {"dtype": "float32", "x64": False, "cache": None, "hooks": 0}


@pytest.mark.parametrize("order", ["configure first", "jax first"])
def test_configure_sets_float64_and_the_cache_whichever_is_imported_first(order, tmp_path):
    pre, post = ("import softbot\nsoftbot.configure()\n", "import jax\n") if order == "configure first" else (
        "import jax\n", "import softbot\nsoftbot.configure()\n")
    out = _fresh(
        f"{pre}{post}import jax, jax.numpy as jnp, os\n"
        "out = {'dtype': str(jnp.zeros(2).dtype), 'x64': bool(jax.config.jax_enable_x64),"
        " 'cache': jax.config.jax_compilation_cache_dir, 'env': os.environ.get('JAX_ENABLE_X64'),"
        " 'child': __import__('subprocess').run([__import__('sys').executable, '-c', 'import jax; "
        "print(jax.config.jax_compilation_cache_dir, jax.config.jax_enable_x64)'], capture_output=True,"
        " text=True).stdout.split()}",
        env=_no_x64_env(tmp_path),
    )
    # a process it starts (a Dask worker, which calls no configure()) has float64 and the same cache
    cache = str(tmp_path / "jaxcache")
    assert out == {"dtype": "float64", "x64": True, "cache": cache, "env": "1", "child": [cache, "True"]}


E, F = "--xla_cpu_multi_thread_eigen", "--xla_cpu_use_fusion_emitters"


@pytest.mark.parametrize("given,want", [
    (None, f"{E}=false {F}=false"),
    ("--xla_cpu_max_isa=AVX", f"--xla_cpu_max_isa=AVX {E}=false {F}=false"),
    (f"{E}=true", f"{E}=true {F}=false"),  # the user's own choice kept
    (f"{F}=true", f"{F}=true {E}=false"),  # so (the test command's other-arithmetic pass)
])
def test_configure_sets_the_eigen_pool_and_the_emitters_unless_the_user_chose(given, want, tmp_path):
    """configure() adds --xla_cpu_multi_thread_eigen=false to XLA_FLAGS (the pool once hung two walking
    batches run side by side: softbot.configuration.single_threaded_eigen) and, with this jaxlib,
    --xla_cpu_use_fusion_emitters=false (compiles far faster: loop_emitters), keeping the user's other flags
    and their own value of either; XLA starts with them and computes."""
    from importlib.metadata import version

    from softbot.configuration import EMITTERS_MEASURED
    if not version("jaxlib").startswith(EMITTERS_MEASURED):
        want = " ".join(w for w in want.split() if not w.startswith(f"{F}=false"))
    env = _no_x64_env(tmp_path)
    env.pop("XLA_FLAGS", None)
    if given is not None:
        env["XLA_FLAGS"] = given
    out = _fresh("import os, softbot\nbefore = os.environ.get('XLA_FLAGS')\nsoftbot.configure()\n"
                 "import jax.numpy as jnp\nout = {'before': before, 'after': os.environ['XLA_FLAGS'], "
                 "'sum': float(jnp.ones(3).sum())}", env=env)
    assert out == {"before": given, "after": want, "sum": 3.0}


def test_the_emitters_flag_is_given_only_to_a_measured_jaxlib(monkeypatch):
    """XLA stops at start-up on a flag it does not know: a jaxlib release not measured with the flag is
    left XLA's default, not given a flag it may have dropped."""
    from softbot.configuration import loop_emitters

    monkeypatch.delenv("XLA_FLAGS", raising=False)
    assert loop_emitters("0.11.0") is False and "XLA_FLAGS" not in os.environ
    assert loop_emitters("0.10.2") is True and os.environ["XLA_FLAGS"] == f"{F}=false"
    monkeypatch.setenv("XLA_FLAGS", f"{F}=true")
    assert loop_emitters("0.10.2") is True and os.environ["XLA_FLAGS"] == f"{F}=true"


def test_the_installed_jaxlib_is_read_without_importing_it_or_package_metadata():
    from importlib.metadata import version

    from softbot.configuration import installed_jaxlib

    assert installed_jaxlib() == version("jaxlib")
    # softbot --help configures too: importing importlib.metadata took 50 ms of it
    out = _fresh("import sys\nfrom softbot.configuration import installed_jaxlib\ninstalled_jaxlib()\n"
                 "out = sorted(m for m in sys.modules if m in ('jaxlib', 'importlib.metadata'))")
    assert out == []


def test_configure_then_a_jax_submodule_import_still_configures(tmp_path):
    out = _fresh("import softbot\nsoftbot.configure(compile_cache=False)\nfrom jax import numpy as jnp\n"
                 "out = str((jnp.ones(1) / 3).dtype)", env=_no_x64_env(tmp_path))
    assert out == "float64"


def test_softbot_refuses_to_compute_in_float32(tmp_path):
    """Without configure(), an entry point that needs float64 refuses in one line naming the fix
    (an equilibrium solve, assembling a frame), rather than returning float32 numbers; inside
    ``jax.enable_x64(True)`` it computes."""
    out = _fresh(
        "import softbot, jax\nfrom softbot.analyses.equilibrium import minimize\n"
        "from softbot.models.frame import FrameBuilder\n"
        "msgs = []\n"
        "for call in (lambda: minimize(lambda x: (x - 1.0) ** 2, 0.0), lambda: FrameBuilder().build()):\n"
        "    try:\n        call()\n        msgs.append('computed')\n"
        "    except softbot.PrecisionError as e:\n        msgs.append(str(e))\n"
        ""
        "with jax.enable_x64(True):\n    x = float(minimize(lambda x: (x - 1.0) ** 2, 0.0).x)\n"
        "out = {'msgs': msgs, 'x': x}",
        env=_no_x64_env(tmp_path),
    )
    assert len(out["msgs"]) == 2
    for m in out["msgs"]:
        assert "float32" in m and "softbot.configure()" in m and "\n" not in m
    assert out["x"] == pytest.approx(1.0, abs=1e-12)


def test_units_registry_is_made_on_first_use_and_is_one():
    out = _fresh(
        "import sys\nimport softbot.units as u\nbefore = 'pint' in sys.modules\n"
        "x = u.parse_quantity('0.31 mm', 'length', 'D')\n"
        "from softbot.units import Q_, ureg\n"
        "out = {'before': before, 'x': x, 'one': Q_ is ureg.Quantity and u.ureg is ureg,"
        " 'q': float(Q_(1.0, 'kV').to('V').magnitude)}"
    )
    assert out == {"before": False, "x": pytest.approx(0.31e-3), "one": True, "q": 1000.0}


def test_range_refusal_imports_no_jax():
    r = _cli(["block", "--D", "0.31mm", "--L", "10mm", "--lambda1", "0.5"])
    assert r["code"] == 2 and "lambda1" in r["stderr"]
    assert "jax" not in r["loaded"] and "jaxlib" not in r["loaded"]


def test_a_unit_parse_does_not_import_dask_yet_dask_still_imports():
    """pint would import dask whenever it is installed (0.1-0.4 s on every refusal); softbot's pint has
    no dask support, and dask itself (the Dask sweeps) still imports afterwards."""
    out = _fresh(
        "import sys\nfrom softbot.units import parse_quantity\nparse_quantity('3 mm', 'length', 'x')\n"
        "before = 'dask' in sys.modules\nimport importlib.util\n"
        "after = importlib.util.find_spec('dask') is not None\n"
        "out = {'before': before, 'installed': after}"
    )
    assert out["before"] is False
    if out["installed"]:
        import dask  # noqa: F401  (importable after pint's import, in this process too)
