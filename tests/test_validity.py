"""The validity envelope (softbot/data/validity/*.toml, softbot.validity).

Every bound in the data files gets, automatically, a case just inside (no flag, no refusal), one at
the limit itself, and one just outside (a flag with its reason, or an InputError naming the field).
The rest checks the data (sources, reasons, units), the loader's refusals of malformed files, and
the issue's examples of absurd input against the paper's own designs, which must lie inside.
"""

from __future__ import annotations

import math
import subprocess
import sys

import pytest

from softbot import validity as val
from softbot.errors import InputError
from softbot.units import SI_UNITS, parse_quantity, registry

ALL = [(f, b) for f in val.families() for b in val.bounds(f)]
IDS = [f"{f}:{b.name}" for f, b in ALL]
REF = 2.0  # the value given to a limit_of quantity (SI): any positive number will do


def _limit(b: val.Bound) -> float:
    lim = b.limit if b.limit_of is None else REF
    assert lim is not None
    return lim


def _step(b: val.Bound) -> float:
    """A step small against the limit (a zero limit gets a step small against the unit)."""
    return 1e-6 * max(abs(_limit(b)), 1e-3)


def _values(b: val.Bound, x: float | list[float]) -> dict[str, float | list[float]]:
    v: dict[str, float | list[float]] = {b.quantity.name: x}
    if b.limit_of is not None:
        v[b.limit_of.name] = REF
    return v


def _inside(b: val.Bound) -> float:
    return _limit(b) - _step(b) if b.side == "max" else _limit(b) + _step(b)


def _outside(b: val.Bound) -> float:
    return _limit(b) + _step(b) if b.side == "max" else _limit(b) - _step(b)


def _names(flags: tuple) -> list[str]:
    return [f.name for f in flags]


def test_there_are_the_families_and_bounds_the_issue_names():
    assert set(val.families()) >= {"blocks", "piezo", "frame"}
    names = {b.name for _, b in ALL}
    for n in ("rod_wider_than_cap", "niti_beyond_superelastic", "niti_not_linear", "free_length_positive",
              "lambda1_beyond_break", "lambda2_beyond_break", "above_breakdown", "above_coercive_field",
              "piezo_voltage_above_tested", "deflection_not_small", "rotation_not_small", "payload_above_calibrated",
              "modes_unresolved", "contact_unresolved", "voltage_above_calibrated", "payload_not_negative"):
        assert n in names, n
    kinds = {b.kind for _, b in ALL}
    assert kinds == {"impossible", "validity"}


@pytest.mark.parametrize("family,b", ALL, ids=IDS)
def test_just_inside_is_answered_without_its_flag(family, b):
    flags = val.check(family, _values(b, _inside(b)))  # an impossible bound would raise here
    assert b.name not in _names(flags)


@pytest.mark.parametrize("family,b", ALL, ids=IDS)
def test_at_the_limit_is_inside_unless_the_bound_is_open(family, b):
    at = _values(b, _limit(b))
    if not b.open:
        assert b.name not in _names(val.check(family, at))
    elif b.kind == "impossible":
        with pytest.raises(InputError):
            val.check(family, at)
    else:
        assert b.name in _names(val.check(family, at))


@pytest.mark.parametrize("family,b", ALL, ids=IDS)
def test_just_outside_is_refused_or_flagged_with_its_reason(family, b):
    x = _outside(b)
    if b.kind == "impossible":
        with pytest.raises(InputError) as e:
            val.check(family, _values(b, x), fields={b.quantity.name: f"--{b.quantity.name}-option"})
        assert e.value.field == f"--{b.quantity.name}-option"
        assert "must be" in e.value.message and b.reason in e.value.message
        assert "\n" not in str(e.value)
        # without a field map the quantity names itself
        with pytest.raises(InputError) as e2:
            val.check(family, _values(b, x))
        assert e2.value.field == b.quantity.name
    else:
        flags = [f for f in val.check(family, _values(b, x)) if f.name == b.name]
        assert len(flags) == 1
        f = flags[0]
        assert f.value == x and f.limit == _limit(b)
        assert b.reason in f.reason and b.source in f.reason and "\n" not in f.reason
        # the reason's numbers in the unit the flag's line shows (display_unit), its value and limit SI
        assert f.reason.startswith(f"{b.quantity.name} = {b.shown(x)}, must be ") and b.shown(f.limit) in f.reason
        assert f"{b.quantity.name} = {b.shown(x)}, must be " in val.short_line(f, width=1000)
        d = f.as_dict()
        assert set(d) == {"name", "value", "limit", "reason"}


def test_a_flags_reason_reads_in_its_display_unit_while_its_value_and_limit_stay_si():
    flags = {f.name: f for f in val.check("blocks", {"film_field": 1.078e8, "breakdown_field": 8e7,
                                                      "niti_strain": 0.02})}
    bd, strain = flags["above_breakdown"], flags["niti_not_linear"]
    assert (bd.value, bd.limit, strain.value, strain.limit) == (1.078e8, 8e7, 0.02, 0.01)
    assert bd.reason.startswith("film_field = 107.8 V/um, must be <= breakdown_field = 80 V/um: the film field")
    assert strain.reason.startswith("niti_strain = 2%, must be <= 1%: ")
    assert val.short_line(bd).startswith("flag above_breakdown: film_field = 107.8 V/um, must be <= 80 V/um (")


@pytest.mark.parametrize("family,b", ALL, ids=IDS)
def test_a_sweep_is_checked_at_its_worst_point(family, b):
    xs = [_inside(b), _outside(b), _inside(b)]
    if b.kind == "impossible":
        with pytest.raises(InputError):
            val.check(family, _values(b, xs))
    else:
        (f,) = [f for f in val.check(family, _values(b, xs)) if f.name == b.name]
        assert f.value == _outside(b)
        assert b.name not in _names(val.check(family, _values(b, [_inside(b)] * 3)))


@pytest.mark.parametrize("family,b", ALL, ids=IDS)
def test_every_bound_has_a_reason_a_source_and_a_limit_of_its_quantitys_dimension(family, b):
    assert b.reason and b.source and "\n" not in b.reason and "\n" not in b.source
    assert b.kind in val.KINDS and b.side in val.SIDES
    assert b.quantity.dimension in SI_UNITS
    if b.limit_of is None:
        assert b.limit_text is not None
        # parses with pint as the quantity's dimension (a wrong or missing unit raises InputError here)
        lim = parse_quantity(b.limit_text, b.quantity.dimension, b.name)
        assert math.isfinite(lim) and lim == b.limit
        ureg = registry()
        assert ureg.Quantity(b.limit_text).dimensionality == ureg.Quantity(1.0, b.quantity.unit).dimensionality
    else:
        assert b.limit_of.dimension == b.quantity.dimension


def test_every_declared_quantity_is_bounded_or_a_limit():
    for f in val.families():
        used = {b.quantity.name for b in val.bounds(f)} | {b.limit_of.name for b in val.bounds(f) if b.limit_of}
        assert set(val.quantities(f)) == used, f


def test_absent_quantities_nan_and_absent_references_are_not_checked():
    assert val.check("blocks", {}) == ()
    assert val.check("blocks", {"niti_strain": float("nan")}) == ()
    assert val.check("blocks", {"film_field": 1e12}) == ()  # no breakdown field given: nothing to compare
    assert val.check("blocks", {"rod_diameter": 0.5e-3}) == ()  # no cap bore given; inside the table


def test_a_misspelt_quantity_is_the_callers_error_and_an_unknown_family_too():
    with pytest.raises(KeyError):
        val.check("blocks", {"rod_diamter": 1e-3})
    with pytest.raises(KeyError):
        val.bounds("no_such_family")


@pytest.mark.parametrize("entry,message", [
    ({"quantity": "x", "kind": "impossible", "side": "max", "limit": "1 m", "reason": "r", "source": "s"}, "no name"),
    ({"name": "b", "quantity": "x", "kind": "maybe", "side": "max", "limit": "1 m", "reason": "r", "source": "s"},
     "kind must be"),
    ({"name": "b", "quantity": "y", "kind": "validity", "side": "max", "limit": "1 m", "reason": "r", "source": "s"},
     "undeclared quantity"),
    ({"name": "b", "quantity": "x", "kind": "validity", "side": "max", "reason": "r", "source": "s"}, "exactly one"),
    ({"name": "b", "quantity": "x", "kind": "validity", "side": "max", "limit_of": "t", "reason": "r", "source": "s"},
     "same dimension"),
    ({"name": "b", "quantity": "x", "kind": "validity", "side": "max", "limit": "1 m", "reason": "r", "source": " "},
     "no source"),
])
def test_a_malformed_entry_is_refused_when_read(entry, message):
    data = {"family": "t", "quantities": {"x": {"dimension": "length"}, "t": {"dimension": "time"}}, "bound": [entry]}
    with pytest.raises(RuntimeError, match=message):
        val._read("t.toml", data)


def test_the_issue_examples_are_refused_or_flagged():
    bore = val.cap_bore(25e-3, 8e-3)
    assert bore == pytest.approx(9e-3)
    # --D "0.31 furlongs": a 62 m rod in a cap that seats 9 mm
    D = parse_quantity("0.31 furlongs", "length", "--D")
    with pytest.raises(InputError, match="fit in the linking cap") as e:
        val.check("blocks", {"rod_diameter": D, "cap_bore": bore}, fields={"rod_diameter": "--D"})
    assert e.value.field == "--D"
    # --D 5mm on a 10 mm block: fits the cap, but far outside the model
    names = _names(val.check("blocks", {"rod_diameter": 5e-3, "cap_bore": bore, "free_length": 10e-3,
                                        "slenderness": val.slenderness(10e-3, 5e-3)}))
    assert names == ["rod_not_slender", "rod_diameter_above_table"]
    # --L 0.1mm, --L 10m
    assert "rod_not_slender" in _names(val.check("blocks", {"slenderness": val.slenderness(0.1e-3, 0.31e-3)}))
    assert "caps_not_small" in _names(val.check("blocks", {"cap_fraction": val.cap_fraction(0.1e-3, 2.5e-3)}))
    assert _names(val.check("blocks", {"free_length": 10.0})) == ["free_length_above_table"]
    # --load 3kg on one block
    assert _names(val.check("blocks", {"payload": 3.0 * 9.80665})) == ["payload_above_calibrated"]
    # walk the crawler at 1e6 V: a 0.2 mm patch of the crawler's PZT (coercive field from the material data)
    from softbot.materials import get_material

    ec = get_material("PZT_RONGZHI").q("coercive_field", "field")
    flags = val.check("piezo", {"piezo_voltage": 1e6, "piezo_field": val.piezo_field(1e6, 0.2e-3),
                                "coercive_field": ec})
    assert _names(flags) == ["above_coercive_field", "piezo_voltage_above_tested"]
    assert flags[0].value == pytest.approx(5e9) and flags[0].limit == pytest.approx(1e6)
    # negative quantities
    with pytest.raises(InputError, match="must be >= 0 N"):
        val.check("blocks", {"payload": -3e-3 * 9.80665}, fields={"payload": "--load"})
    with pytest.raises(InputError, match="must be > 0 Hz"):
        val.check("frame", {"drive_frequency": -5.0}, fields={"drive_frequency": "--freq"})


def test_the_papers_designs_and_experiments_lie_inside():
    """The 84 look-up-table designs, at the paper's voltages and loads, raise no flag on their inputs."""
    from softbot.components.block_defaults import PAPER_DEFAULTS as P
    from softbot.materials import get_material
    from softbot.models.designs import PAPER_LOADS_G, all_designs

    bore = val.cap_bore(P["d_cap"], P["h"])
    for _, D, L, lam1 in all_designs():
        flags = val.check("blocks", {
            "rod_diameter": D, "cap_bore": bore, "free_length": L, "lambda1": lam1, "lambda2": 2.5 / lam1,
            "film_thickness": P["t0"], "block_mass": P["block_mass"], "slenderness": val.slenderness(L, D),
            "cap_fraction": val.cap_fraction(L, P["L_rigid"]), "voltage": [0.0, 2800.0],
            "payload": [w * 1e-3 * 9.80665 for w in PAPER_LOADS_G],
        })
        assert flags == (), (D, L, lam1, flags)
    # the table's stated angle span, 3 deg (ID 64, stiffest) to 30 deg (ID 21, most compliant), strains the
    # rods well within their linear range; the paper's films at 2.8 kV stay below breakdown
    for D, L, deg in ((0.763e-3, 10e-3, 3.0), (0.31e-3, 15e-3, 30.0)):
        eps = val.niti_bending_strain(D, math.radians(deg), L)
        assert eps < 0.006 and val.check("blocks", {"niti_strain": eps}) == ()
    eb = get_material("ELASTOSIL_2030").q("breakdown_field", "field")
    assert val.check("blocks", {"film_field": 2800.0 / P["t0"], "breakdown_field": eb}) == ()
    # the crawler as published: 120 V on a 0.2 mm patch is 0.6 kV/mm, below the coercive field
    ec = get_material("PZT_RONGZHI").q("coercive_field", "field")
    assert val.check("piezo", {"piezo_voltage": 120.0, "piezo_field": val.piezo_field(120.0, 0.2e-3),
                               "coercive_field": ec, "patch_thickness": 0.2e-3, "patch_length": 60e-3}) == ()


def test_helpers():
    assert val.niti_bending_strain(0.5e-3, -0.2, 10e-3) == pytest.approx(0.5 * 0.5e-3 * 0.2 / 10e-3)
    assert val.cap_fraction(10e-3, 2.5e-3) == pytest.approx(1 / 6)
    assert val.piezo_field(-120.0, 0.2e-3) == pytest.approx(6e5)
    assert val.deflection_ratio(-1e-3, 2e-3) == pytest.approx(0.5)
    # h = 1 / (240 Hz x 400): a 16 kHz mode has omega h = 1.05, past modes_unresolved's 0.5
    r = val.step_ratio(2 * math.pi * 16e3, 240.0, 400)
    assert r == pytest.approx(2 * math.pi * 16e3 / 96e3)
    assert _names(val.check("frame", {"mode_step": r})) == ["modes_unresolved"]
    import numpy as np

    eps = val.niti_bending_strain(0.31e-3, np.array([0.1, -0.3]), 15e-3)
    assert eps.shape == (2,) and np.all(eps > 0)
    assert _names(val.check("blocks", {"niti_strain": eps * 10})) == ["niti_not_linear"]


def test_a_refusal_imports_no_jax():
    code = ("import sys\nfrom softbot import validity as v\nfrom softbot.errors import InputError\n"
            "try:\n    v.check('blocks', {'rod_diameter': 1.0, 'cap_bore': 9e-3})\n"
            "except InputError as e:\n    print(e.field)\nprint('jax' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.split()
    assert out == ["rod_diameter", "False"]


OPS = {("max", False): "≤", ("max", True): "<", ("min", False): "≥", ("min", True): ">"}


def doc_row(b: val.Bound) -> str:
    """The row of docs/validity.md for one bound (``python tests/test_validity.py`` prints them all)."""
    lim = f"`{b.limit_of.name}`" if b.limit_of else b.limit_text

    def cell(s: str) -> str:
        return s.replace("|", "\\|")

    return (f"| `{b.name}` | `{b.quantity.name}` | {b.kind} | {OPS[(b.side, b.open)]} {lim} | {cell(b.reason)} "
            f"| {cell(b.source)} |")


def test_the_docs_table_lists_every_bound_as_the_data_has_it():
    from pathlib import Path

    doc = (Path(__file__).resolve().parents[1] / "docs" / "validity.md").read_text(encoding="utf-8")
    missing = [b.name for _, b in ALL if doc_row(b) not in doc]
    assert not missing, f"docs/validity.md is out of date for {missing} (python tests/test_validity.py prints rows)"


if __name__ == "__main__":
    for fam in val.families():
        print(f"## {fam}\n")
        for bb in val.bounds(fam):
            print(doc_row(bb))
        print()
