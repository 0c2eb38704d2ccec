"""A frame's static deflection against the small-deflection bounds (data/validity/frame.toml), on a
cantilever whose tip deflection P L^3 / 3EI and tip rotation P L^2 / 2EI are known in closed form."""

from __future__ import annotations

import numpy as np
import pytest

from softbot.analyses.frame_envelope import deflection_flags
from softbot.analyses.harmonic import static
from softbot.models.frame import FrameBuilder, Section

E, B, T, L = 2.0e11, 0.01, 0.005, 1.0
EI = E * B * T**3 / 12


def _cantilever():
    fb = FrameBuilder()
    fb.node("A", 0.0, 0.0)
    fb.node("B", L, 0.0)
    fb.beam("A", "B", Section.rectangle(B, T, E, 0.3, 7800.0), elements=8)
    fb.support("A", "x", "y", "rotation")
    return fb.build()


def _tip(model, P):
    f = np.zeros(model.n_dof)
    f[model.dof("B", "y")] = P
    return static(model, f).u


def test_the_depth_is_the_sections():
    assert np.allclose(_cantilever().element_thickness, T)


@pytest.mark.parametrize(("ratio", "flagged"), [(0.49, False), (0.51, True)])
def test_deflection_over_depth(ratio, flagged):
    m = _cantilever()
    P = ratio * T * 3 * EI / L**3  # tip deflection = ratio x depth (its rotation 1.5 w/L stays < 0.1 rad)
    names = {f.name for f in deflection_flags(m, _tip(m, P))}
    assert ("deflection_not_small" in names) is flagged
    assert "rotation_not_small" not in names


def test_rotation():
    m = _cantilever()
    # a long slender cantilever: rotation past 0.1 rad while w/t is checked on its own
    P = 0.105 * 2 * EI / L**2
    flags = {f.name: f for f in deflection_flags(m, _tip(m, P))}
    assert "rotation_not_small" in flags and flags["rotation_not_small"].value == pytest.approx(0.105, rel=1e-6)
    assert "source:" in flags["rotation_not_small"].reason
    P = 0.095 * 2 * EI / L**2
    assert "rotation_not_small" not in {f.name for f in deflection_flags(m, _tip(m, P))}


def test_a_payload_the_frame_cannot_carry_is_flagged(capsys):
    """`modes` holds the frame's sag under its weight and payload against small deflection: the paper's
    9 g rides well inside it, 2 kg on the same arch does not."""
    import json
    from pathlib import Path

    from softbot.interfaces.cli.main import main

    robot = str(Path(__file__).resolve().parents[1] / "examples" / "bristle_robot.toml")
    assert main(["modes", robot, "--n", "1", "--set", "payload=9g", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["flags"] == []
    assert main(["modes", robot, "--n", "1", "--set", "payload=2kg", "--json"]) == 0
    names = {f["name"] for f in json.loads(capsys.readouterr().out)["flags"]}
    assert "deflection_not_small" in names
