import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from softbot.components.dea_block import G
from softbot.errors import InputError
from softbot.studies.materials.measurements import parse_measurements

HEADER = "D [mm],L [mm],lambda1,voltage [kV],load [g],theta [deg]"


def test_units_in_headers_are_honoured():
    m = parse_measurements(HEADER + "\n0.31,10,1.8,2.8,3,20\n")
    assert m.D[0] == pytest.approx(0.31e-3) and m.L[0] == pytest.approx(0.01)
    assert m.voltage[0] == pytest.approx(2800) and m.load[0] == pytest.approx(3e-3 * G)
    assert m.theta[0] == pytest.approx(np.radians(20))
    m2 = parse_measurements(
        "D [um],L [cm],lambda1,voltage [V],load [N],theta [rad],lambda2\n310,1,1.8,2800,0.1,0.3,1.4\n"
    )
    assert m2.D[0] == pytest.approx(0.31e-3) and m2.L[0] == pytest.approx(0.01) and m2.load[0] == pytest.approx(0.1)
    assert m2.extra["lambda2"][0] == pytest.approx(1.4)


@pytest.mark.parametrize(
    "text",
    [
        "",
        "\n\n",
        HEADER + "\n",
        "D,L [mm],lambda1,voltage [kV],load [g],theta [deg]\n1,1,1.5,1,1,1\n",
        "D [mm],L [mm],lambda1,voltage [kV],load [g]\n1,1,1.5,1,1\n",
        HEADER + "\n0.31,10,1.8,2.8,3\n",
        HEADER + "\n0.31,10,1.8,2.8,3,abc\n",
        HEADER + "\n0.31,10,0.9,2.8,3,10\n",
        HEADER + "\n-0.31,10,1.8,2.8,3,10\n",
        HEADER + "\n0.31,10,1.8,2.8,3,nan\n",
        "D [mm],L [mm],lambda1,voltage [kV],load [m],theta [deg]\n0.31,10,1.8,2.8,3,10\n",
        "D [mm],L [mm],lambda1,voltage [kV],load [g],theta [deg],bogus\n0.31,10,1.8,2.8,3,10,1\n",
        "D [mm],D [mm],L [mm],lambda1,voltage [kV],load [g],theta [deg]\n1,1,10,1.8,2.8,3,10\n",
    ],
)
def test_malformed_csv_is_one_line_input_error(text):
    with pytest.raises(InputError) as e:
        parse_measurements(text, "data.csv")
    assert "\n" not in str(e.value)


@settings(max_examples=300, deadline=None)
@given(st.text(alphabet="Dlambda1Lvoltheta[]kVmgd,.0123456789 \n-e", max_size=120))
def test_csv_parser_only_ever_raises_input_error(text):
    try:
        m = parse_measurements(text)
    except InputError:
        return
    assert len(m) >= 1 and np.all(np.isfinite(m.theta))


@settings(max_examples=100, deadline=None)
@given(st.lists(st.tuples(st.floats(0.1, 1), st.floats(5, 20), st.floats(1.01, 2.4), st.floats(0, 3),
                          st.floats(0, 30), st.floats(-40, 40)), min_size=1, max_size=8))
def test_csv_roundtrip(rows):
    text = HEADER + "\n" + "\n".join(",".join(repr(x) for x in r) for r in rows) + "\n"
    m = parse_measurements(text)
    assert len(m) == len(rows)
    np.testing.assert_allclose(m.D, [r[0] * 1e-3 for r in rows], rtol=1e-12)
    np.testing.assert_allclose(m.theta, np.radians([r[5] for r in rows]), rtol=1e-12)
