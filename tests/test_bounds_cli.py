import json
import subprocess
import sys

import numpy as np
import pytest

from shearopt import Gains, paper_bounds
from shearopt.cli import main


def test_bounds_by_hand(paper, paper_gains):
    r = paper_bounds(paper, paper_gains)
    c = 0.0925
    assert r.quoted.k2_max == pytest.approx(246.74 / (2 * c))
    assert r.computed.lambda1 == pytest.approx(78.91 * (1.87510407 / 0.6) ** 4, rel=1e-8)
    assert r.quoted.k1_min == pytest.approx(4 * 0.6 / 78.91 * c * 0.5 * 0.85)
    assert r.quoted.k1_max == pytest.approx(78.91 / (0.85 * 0.6) / c**2)
    assert r.lambda1_ratio == pytest.approx(r.computed.lambda1 / (25 * np.pi**2), rel=1e-4)
    assert not paper_bounds(paper, Gains(0.85, 79.2, 2000.0)).quoted.holds
    assert paper_bounds(paper, Gains(0.85, 79.2, 2000.0)).computed.holds


def test_cli_tables_and_json(capsys):
    assert main(["bounds"]) == 0
    assert "246.74" in capsys.readouterr().out
    assert main(["spectrum", "--omega-max", "600", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    im = [e["im"] for e in data["eigenvalues"] if e["im"] > 0]
    assert im[0] == pytest.approx(86.6596, rel=1e-5)


@pytest.mark.parametrize(
    "argv,word",
    [
        (["spectrum", "--alpha", "-1"], "alpha"),
        (["spectrum", "--k", "nan"], "k"),
        (["spectrum", "--gauge-spacing", "1.0"], "gauge_spacing"),
        (["spectrum", "--n-modes", "0"], "n_modes"),
        (["bounds", "--k1", "abc"], "k1"),
    ],
)
def test_cli_bad_input_one_line_exit_2(argv, word):
    proc = subprocess.run([sys.executable, "-m", "shearopt", *argv], capture_output=True, text=True)
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and word in lines[0] and lines[0].startswith("shearopt: error:")
