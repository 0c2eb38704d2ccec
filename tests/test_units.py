import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from softbot.errors import InputError
from softbot.units import parse_quantity, parse_range


@pytest.mark.parametrize(
    "text,dim,expected",
    [
        ("0.31 mm", "length", 0.31e-3),
        ("0.31mm", "length", 0.31e-3),
        ("2.8 kV", "voltage", 2800.0),
        ("9 g", "mass", 9e-3),
        ("30deg", "angle", math.radians(30)),
        ("50 um", "length", 50e-6),
        ("50.2353 GPa", "pressure", 50.2353e9),
        ("80 V/um", "field", 80e6),
        ("1.5", "dimensionless", 1.5),
        (1.5, "dimensionless", 1.5),
    ],
)
def test_parse_quantity_to_si(text, dim, expected):
    assert parse_quantity(text, dim, "x") == pytest.approx(expected, rel=1e-12)


@pytest.mark.parametrize(
    "text,dim",
    [("3", "length"), (3.0, "length"), ("3 kg", "length"), ("abc", "mass"), ("", "voltage"), ("1 mm", "dimensionless"),
     ("30", "angle"), ("nan mm", "length"), ("inf V", "voltage"), ("mm", "length")],
)
def test_parse_quantity_rejects(text, dim):
    with pytest.raises(InputError) as e:
        parse_quantity(text, dim, "field_x")
    assert str(e.value).startswith("field_x:")
    assert "\n" not in str(e.value)


def test_parse_range_inclusive_and_lists():
    v = parse_range("0:2.8:0.1kV", "voltage", "--voltage")
    assert len(v) == 29 and v[0] == 0 and v[-1] == pytest.approx(2800.0)
    np.testing.assert_allclose(parse_range("1,3,6g", "mass", "--load"), [1e-3, 3e-3, 6e-3])
    np.testing.assert_allclose(parse_range("1g,3 g,0.006kg", "mass", "--load"), [1e-3, 3e-3, 6e-3])
    for bad in ["0:1kV", "1:0:0.1kV", "0:1:0kV", "1,,2V", "", "0:1:-1kV"]:
        with pytest.raises(InputError):
            parse_range(bad, "voltage", "--voltage")


@settings(max_examples=300, deadline=None)
@given(st.text(max_size=25))
def test_parse_quantity_only_ever_raises_input_error(text):
    for dim in ("length", "voltage", "dimensionless", "angle"):
        try:
            v = parse_quantity(text, dim, "f")
        except InputError as e:
            assert "\n" not in str(e)
        else:
            assert math.isfinite(v)


@settings(max_examples=200, deadline=None)
@given(st.text(alphabet="0123456789.:,-+eEkVmgu ", max_size=20))
def test_parse_range_only_ever_raises_input_error(text):
    try:
        v = parse_range(text, "voltage", "--voltage")
    except InputError:
        return
    assert v.size >= 1 and np.all(np.isfinite(v))


@settings(max_examples=100, deadline=None)
@given(st.floats(min_value=1e-6, max_value=1e6, allow_nan=False), st.sampled_from(["mm", "um", "m", "cm", "in"]))
def test_parse_quantity_roundtrip(x, unit):
    factor = {"mm": 1e-3, "um": 1e-6, "m": 1.0, "cm": 1e-2, "in": 0.0254}[unit]
    assert parse_quantity(f"{x!r} {unit}", "length", "f") == pytest.approx(x * factor, rel=1e-12)


_RACE = """
import sys, threading, time
from softbot.units import parse_quantity
start = threading.Barrier(8)
errors = []
def parse():
    start.wait()
    try:
        assert parse_quantity("1 mm", "length", "f") == 1e-3
    except Exception as exc:
        errors.append(repr(exc))
def registry(delay):
    start.wait()
    time.sleep(delay)  # while a parse thread is still importing pint
    try:
        from softbot.units import ureg
        assert ureg.Quantity(1.0, "mm").to("m").magnitude == 1e-3
    except Exception as exc:
        errors.append(repr(exc))
threads = [threading.Thread(target=parse) for _ in range(4)] + [
    threading.Thread(target=registry, args=(d,)) for d in (0.005, 0.02, 0.05, 0.1)]
[t.start() for t in threads]
[t.join() for t in threads]
assert "pint" in sys.modules and "dask" not in sys.modules or sys.modules["dask"] is not None
print(errors or "ok")
"""


def test_the_registry_is_made_once_when_threads_ask_for_it_at_once():
    """A fresh process whose threads parse a unit and ask for the registry at the same moment: each gets a
    whole pint, none a half-imported one (the explorer's first walk and chain answer once raced so)."""
    import subprocess
    import sys

    for _ in range(3):
        out = subprocess.run([sys.executable, "-c", _RACE], capture_output=True, text=True, timeout=120)
        assert out.returncode == 0 and out.stdout.strip() == "ok", out.stdout + out.stderr


def test_kept_unit_definitions_give_the_registry_pint_parses_and_a_broken_file_is_parsed_anew(tmp_path, monkeypatch):
    """softbot.configure keeps pint's parsed definitions (units.keep_definitions): the registry loaded from
    them reads quantities as the parsed one does, and a file another process left half-written is not an
    error (pint writes its cache files in place)."""
    from softbot import configuration, units

    monkeypatch.setattr(units, "_DEFINITIONS", [])
    units.keep_definitions(str(tmp_path))
    parsed = units._new_registry()
    kept = sorted(tmp_path.glob("*.pickle"))
    assert kept, "no definitions were kept"
    loaded = units._new_registry()
    for f in kept:
        f.write_bytes(f.read_bytes()[:40])  # half-written
    (tmp_path / "mine.pickle").write_bytes(b"not pint's")
    broken = units._new_registry()
    assert [f.name for f in tmp_path.iterdir()] == ["mine.pickle"]  # pint's broken files gone, nothing else
    anew = units._new_registry()
    assert sorted(tmp_path.glob("*.pickle")) == sorted([*kept, tmp_path / "mine.pickle"])  # written anew
    units.keep_definitions(None)
    plain = units._new_registry()
    for r in (parsed, loaded, broken, anew, plain):
        assert r.Quantity("0.31 mm").to("m").magnitude == pytest.approx(3.1e-4, rel=1e-15)
        assert r.Quantity("2.8 kV/um").to("V/m").magnitude == pytest.approx(2.8e9, rel=1e-15)
        assert r.Quantity("9 g").to_base_units().magnitude == pytest.approx(9e-3, rel=1e-15)
    # kept wherever the compile cache is, nowhere where there is none
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert configuration.units_dir(False) is None
    assert configuration.units_dir(tmp_path / "jax") == str(tmp_path / "xdg" / "softbot" / "units")
    monkeypatch.setenv("SOFTBOT_JAX_CACHE", "0")
    assert configuration.units_dir() is None
