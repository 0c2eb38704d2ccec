"""The one registry of robot kinds: every output has one name and one pint unit, the same in sweep,
fit and the CLI; a kind is decided once, when the file is read."""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

import numpy as np
import pytest

from softbot.errors import InputError
from softbot.robotfile.document import kind_name, load_robot_file, with_values
from softbot.studies.engines import fit
from softbot.studies.kinds import registry as kinds
from softbot.units import ureg

ROOT = Path(__file__).resolve().parents[1]
CHAIN = 'kind = "chain"\nname = "two blocks"\nblocks = [36, 36]\nvoltage = "2.8 kV"\n'


def _member(name: str) -> str:
    return name.replace("{j}", "1")


def test_every_output_has_a_pint_unit_and_fit_names_it_the_same() -> None:
    assert set(kinds.KINDS) == {"frame", "walker", "chain", "gripper"}
    with pytest.raises(TypeError):
        kinds.KINDS["x"] = kinds.KINDS["frame"]  # type: ignore[index]  # read-only
    for kind in kinds.KINDS.values():
        names = [o.name for o in kind.outputs]
        assert len(names) == len(set(names)), kind.name
        assert kind.envelope.bounds(), kind.name  # its validity family exists
        for o in kind.outputs:
            assert o.description, o.name
            if o.unit:
                ureg.Unit(o.unit)  # a unit pint knows
                assert not re.search(r"_(hz|n|mm|um|deg|kv|m_s|mm_s)$", o.name) or o.unit != ""
            factor = o.si_factor()
            assert factor > 0 and math.isfinite(factor)
            assert kind.output(_member(o.name)) is o
            # fit reads a target of this name, or of an old name of it, as this output
            info = fit.output_info(_member(o.name))
            assert info.name == _member(o.name) and info.unit == o.unit
            for alias in o.aliases:
                assert fit.output_info(_member(alias)).name == _member(o.name)
    # an output's name says its unit where it has one (the unit itself is never read from the name)
    assert kinds.KINDS["frame"].output("f1").canonical("f3") == "f3_hz"
    assert kinds.KINDS["walker"].output("walk.step_um").unit == "um"
    assert kinds.KINDS["chain"].output("chain.theta2").canonical("chain.theta2") == "theta2_deg"
    with pytest.raises(InputError, match="unknown output"):
        fit.output_info("tip_x_cm")


def test_the_kind_is_decided_once_when_the_file_is_read() -> None:
    kinds_of = {p.name: kind_name(load_robot_file(p)) for p in sorted((ROOT / "examples").glob("*.toml"))}
    assert kinds_of["piezo_crawler.toml"] == "walker" and kinds_of["gripper.toml"] == "gripper"
    assert kinds_of["finger_chain.toml"] == "chain"
    crawler = load_robot_file(ROOT / "examples" / "piezo_crawler.toml")
    still = {k: v for k, v in crawler.items() if k != "walk"}
    assert kinds.kind_of(still).name == "frame"
    with pytest.raises(InputError, match="unknown robot kind 'boat'"):
        kinds.kind_of({"kind": "boat"})
    # no other place asks whether a document walks
    forks = [f"{p.relative_to(ROOT)}:{i}" for p in (ROOT / "src").rglob("*.py")
             for i, line in enumerate(p.read_text(encoding="utf-8").splitlines(), 1)
             if '"walk" in' in line or '"walk" not in' in line]
    assert forks == []


def test_sweep_fit_and_the_cli_give_one_chain_output_the_same_name_and_value(tmp_path, capsys) -> None:
    from softbot.interfaces.cli.main import main
    from softbot.studies.engines import sweep as sw

    p = tmp_path / "chain.toml"
    p.write_text(CHAIN)
    doc = load_robot_file(p)
    kind = kinds.kind_of(doc)
    res = sw.run_sweep(doc, [sw.parse_axis(doc, "voltage=1,2kV")])
    assert not res.failed.any()
    expected = {o.name.format(j=j) for o in kind.outputs if o.default for j in (1, 2)}  # two blocks
    assert set(res.outputs) == expected
    for k in res.outputs:
        assert res.unit(k) == kind.output(k).unit  # declared by the output, not read from its name
    # fit at 2 kV: the same outputs by their names and by the names fit knew them by, in SI
    at2 = fit.evaluate(with_values(doc, {"voltage": "2 kV"}),
                       ["tip_x_mm", "chain.tip_x", "total_theta_deg", "chain.total_theta", "theta2_deg"])
    assert at2["tip_x_mm"] == at2["chain.tip_x"]
    assert at2["tip_x_mm"] == pytest.approx(1e-3 * res.outputs["tip_x_mm"][1], rel=1e-10)
    assert at2["total_theta_deg"] == at2["chain.total_theta"]
    assert at2["total_theta_deg"] == pytest.approx(math.radians(res.outputs["total_theta_deg"][1]), rel=1e-10)
    # the angles add up: the total is the blocks' sum, in every unit
    theta = [res.outputs[f"theta{j}_deg"][1] for j in (1, 2)]
    assert res.outputs["total_theta_deg"][1] == pytest.approx(sum(theta), rel=1e-12)
    assert at2["theta2_deg"] == pytest.approx(math.radians(theta[1]), rel=1e-10)
    # the CLI's sweep names them so too, with the same numbers
    assert main(["sweep", str(p), "--over", "voltage=1,2kV", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert set(expected) <= set(out)
    np.testing.assert_allclose(out["tip_x_mm"], res.outputs["tip_x_mm"], rtol=1e-12)
