"""The command line as a user meets it: tables, JSON, verdict lines, and every bad input
of every subcommand answered by one line naming the option, exit 2, before any work."""

import json
import subprocess
import sys

import numpy as np
import pytest

from shearopt import Gains, paper_bounds
from shearopt.cli import build_parser, main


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


@pytest.mark.slow
def test_spectrum_table_has_a_verdict_line(capsys):
    assert main(["spectrum", "--omega-max", "600"]) == 0
    out = capsys.readouterr().out
    assert "verdict: exponentially stable" in out
    assert main(["spectrum", "--omega-max", "600", "--k1", "-5"]) == 0
    assert "verdict: unstable" in capsys.readouterr().out
    assert main(["spectrum", "--omega-max", "600", "--motor-lag", "0.002"]) == 0
    assert "verdict: not exponentially stable" in capsys.readouterr().out


@pytest.mark.slow
def test_spectrum_json_and_damped_modal(capsys):
    assert main(["spectrum", "--omega-max", "600", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    im = [e["im"] for e in data["listed"] if e["im"] > 0]
    assert im[0] == pytest.approx(86.6596, rel=1e-5)
    assert data["verdict"] == "exponentially stable" and data["method"] == "exact"
    # modal damping: the modal model with its resolution check (no self-comparison)
    assert main(["spectrum", "--damping-ratio", "0.01", "--omega-max", "600", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["method"] == "modal" and any(e["resolved"] for e in data["listed"])


@pytest.mark.slow
def test_bounds_and_delay_commands(capsys):
    assert main(["bounds"]) == 0
    assert "246.74" in capsys.readouterr().out
    assert main(["delay", "--motor-lag", "0.002", "--viscous-damping", "40", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert 0 < d["delay_margin_s"] < 1 and d["robust_to_small_delays"]
    assert main(["delay"]) == 0
    assert "tau* = 0" in capsys.readouterr().out  # the ideal servo is not delay-robust


@pytest.mark.slow
def test_map_command(tmp_path, capsys):
    argv = ["map", "--k", "0.2:2:4", "--k1", "40,79.2", "--k2", "0.5", "--n-modes", "6"]
    assert main([*argv, "--serial", "--no-progress", "--out", str(tmp_path), "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["points"] == 8 and (tmp_path / "map.nc").exists() and (tmp_path / "map.png").exists()


@pytest.mark.xdist_group("numba")  # the kernel compiles once (see test_aberth.py)
def test_map_command_structured_kernel_gives_the_dense_map(tmp_path, capsys):
    """--kernel structured: the same verdicts as the dense kernel (the kernels' roots are
    compared point by point in tests/test_aberth.py)."""
    argv = ["map", "--k", "0.2:2:4", "--k1", "40,79.2", "--k2", "0.5", "--n-modes", "6"]
    argv += ["--serial", "--no-progress", "--json"]
    out = {}
    for kern in ("dense", "structured"):
        assert main([*argv, "--kernel", kern, "--out", str(tmp_path / kern)]) == 0
        capsys.readouterr()
        import xarray as xr

        with xr.open_dataset(tmp_path / kern / "map.nc") as ds:
            out[kern] = ds.load()
    assert (out["dense"].stable.values == out["structured"].stable.values).all()
    assert np.allclose(out["dense"].decay_rate, out["structured"].decay_rate, rtol=1e-9)


def test_help_shows_defaults_and_units():
    text = build_parser()._subparsers._group_actions[0].choices["spectrum"].format_help()
    assert "(default: 78.91)" in text and "[N m^3/kg]" in text


BAD = [
    (["spectrum", "--alpha", "-1"], "--alpha"),
    (["spectrum", "--k", "nan"], "--k"),
    (["spectrum", "--k", "abc"], "--k"),
    (["spectrum", "--gauge-spacing", "1.0"], "--gauge-spacing"),
    (["spectrum", "--n-modes", "0"], "--n-modes"),
    (["spectrum", "--n-modes", "100000"], "--n-modes"),
    (["spectrum", "--omega-max", "0"], "--omega-max"),
    (["spectrum", "--sensor", "laser"], "--sensor"),
    (["spectrum", "--motor", "torque"], "--motor-lag"),
    (["spectrum", "--damping-ratio", "1.5"], "--damping-ratio"),
    (["spectrum", "--method", "magic"], "--method"),
    (["bounds", "--k1", "abc"], "--k1"),
    (["bounds", "--payload-ratio", "-1"], "--payload-ratio"),
    (["map", "--var", "nonsense"], "--var"),
    (["map", "--k", "0:1:0"], "--k"),
    (["map", "--k1", "1:1:5"], "--k1"),
    (["map", "--k2", "1,1"], "--k2"),
    (["map", "--loop", "digital"], "--loop"),
    (["map", "--sample-time", "abc"], "--sample-time"),
    (["map", "--store", "x.h5"], "store"),
    (["map", "--var", "delay_margin", "--loop", "sampled"], "--var delay_margin"),
    (["delay", "--omega-max", "-3"], "--omega-max"),
    (["delay", "--input-delay", "-1"], "--input-delay"),
    (["design", "--method", "magic"], "--method"),
    (["design", "--scenarios", "payload=0:1"], "--scenarios"),
    (["design", "--scenarios", "payload_ratio=1:0"], "--scenarios"),
    (["design", "--rho-max", "2"], "--rho-max"),
    (["design", "--target", "x"], "--target"),
    (["validate", "--bogus"], "--bogus"),
    (["reproduce", "--out", "/proc/forbidden/x"], "--out"),
]


@pytest.mark.parametrize("argv,word", BAD)
def test_bad_input_one_line_exit_2(argv, word, capsys):
    """In this process (what ``python -m shearopt`` runs; the subprocess test below checks
    the real process for a few of them): exit 2 and one line on stderr naming the option."""
    try:
        rc = main(argv)
    except SystemExit as exc:  # argparse's own errors
        rc = exc.code
    err = capsys.readouterr().err
    assert rc == 2, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("shearopt: error:"), err
    assert word in lines[0], lines[0]


@pytest.mark.slow
@pytest.mark.parametrize("argv,word", [BAD[2], BAD[19], BAD[28]])
def test_bad_input_one_line_exit_2_in_a_process(argv, word):
    proc = subprocess.run(
        [sys.executable, "-m", "shearopt", *argv], capture_output=True, text=True, timeout=60
    )
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("shearopt: error:"), proc.stderr
    assert word in lines[0], lines[0]


def test_out_that_is_a_file(tmp_path, capsys):
    f = tmp_path / "file"
    f.write_text("x")
    assert (
        main(["map", "--k", "1", "--k1", "1,2", "--out", str(f), "--serial", "--no-progress"]) == 2
    )
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--out" in err


@pytest.mark.slow
def test_exact_map_command_and_negative_axis_values(tmp_path, capsys):
    """--loop exact labels the regions of the exact boundary; an axis starting below zero
    is a value, not an option (--k1 -50:400:6). Oracle: the exact boundary of this slice
    is the line k1 = 0 (F(0) = c k1 / ...; tests/test_boundary_sampled.py), so the points
    with k1 < 0 are unstable and those with k1 > 0 stable."""
    from shearopt.cli import main

    out = tmp_path / "m"
    argv = ["map", "--loop", "exact", "--k", "0.2:2:5", "--k1", "-50:400:6", "--k2", "0.5"]
    assert main(argv + ["--out", str(out), "--json", "--no-progress"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["points"] == 30 and summary["exponentially_stable"] == 25
    assert (
        main(["map", "--loop", "exact", "--k", "0.2:2:5", "--out", str(out), "--var", "zeta_min"])
        == 2
    )
    assert "--var stable" in capsys.readouterr().err


def _strict_json(text):
    """json.loads that refuses Infinity and NaN, as RFC 8259 parsers do."""

    def refuse(name):
        raise ValueError(f"not JSON: {name}")

    return json.loads(text, parse_constant=refuse)


@pytest.mark.parametrize(
    "argv",
    [
        ["delay", "--json"],  # tau* = 0 and limsup |L| = inf at the paper's ideal servo
        ["delay", "--json", "--k", "0"],  # no crossing frequency (NaN)
        ["bounds", "--json"],
        ["spectrum", "--json", "--omega-max", "300", "--input-delay", "0.001"],
    ],
)
def test_json_output_is_strict(argv, capsys):
    """Every --json output parses as strict JSON: infinities are the strings 'inf' and
    '-inf', NaN is null (0.2.0's 'delay --json' printed Infinity)."""
    assert main(argv) == 0
    out = _strict_json(capsys.readouterr().out)
    if argv[0] == "delay" and "--k" not in argv:
        assert out["high_frequency_loop_gain"] == "inf"
    if "--k" in argv:
        assert out["crossing_frequency_rad_s"] is None


def test_delay_refuses_an_input_delay_it_would_ignore(capsys):
    """tau* is measured from the delay-free loop: a given --input-delay changed nothing
    in 0.2.0; now it is refused with one line (exit 2)."""
    assert main(["delay", "--input-delay", "0.001"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--input-delay" in err[0]


def test_map_default_axes_are_the_ones_help_shows():
    """'map' without --k1 used a 40-point k1 axis while --help said 'default: None'
    (issue 26): the help now shows the axis string, and that string is what is used."""
    import re

    parser = build_parser()
    sub = next(a for a in parser._actions if a.dest == "command").choices["map"]
    text = sub.format_help()
    ns = parser.parse_args(["map"])
    for opt, dest in (("--k", "k"), ("--k1", "k1"), ("--k2", "k2")):
        shown = re.search(rf"^\s+{opt} \S+\s+.*\(default: ([^)]+)\)$", text, re.M).group(1)
        used = getattr(ns, dest)
        if ":" in shown:
            a, b, n = shown.split(":")
            expect = np.linspace(float(a), float(b), int(n))
        else:
            expect = np.array([float(shown)])
        np.testing.assert_array_equal(np.atleast_1d(used), expect)


def test_spectrum_of_the_digital_loop(capsys):
    """'spectrum --sample-time' (issue 26: it was refused): the listed values are
    ln(z) / T of the eigenvalues z of the 16-mode sampled loop, computed here directly
    from its matrices, and the verdict is the sampled map point's."""
    from shearopt import ArmParams
    from shearopt.maps import map_point
    from shearopt.sampled import sampled_loop

    argv = ["spectrum", "--sample-time", "0.004", "--damping-ratio", "0.01", "--json"]
    assert main(argv) == 0
    out = _strict_json(capsys.readouterr().out)
    p, g = ArmParams.paper().replace(damping_ratio=0.01), Gains.paper_set_point()
    z = np.linalg.eigvals(sampled_loop(p, 0.004, 16).closed_loop(g))
    lam = np.log(z[np.abs(z) > 1e-10].astype(complex)) / 0.004
    got = np.array(out["values_re"]) + 1j * np.array(out["values_im"])
    for v in got[np.array(out["resolved"])]:
        assert np.min(np.abs(lam - v)) <= 1e-8 * max(abs(v), 1.0)
    assert out["exponentially_stable"] == map_point(p, g, sample_time=0.004)["stable"]


def test_design_takes_gains_and_search_bounds(tmp_path, capsys):
    """'design --k --k1 --k2' and '--k1-bounds' (issue 26: the API took them, the CLI
    did not): the fixed gains are the design's, the bounds hold the optimum, a partial
    gain set or a gains design with fixed gains is refused with one line."""
    common = ["--quick", "--json", "--no-progress"]
    assert main(["design", *common, "--k1-bounds", "50:60", "--out", str(tmp_path / "a")]) == 0
    k1 = _strict_json(capsys.readouterr().out)["gains"][1]
    assert 50.0 <= k1 <= 60.0
    argv = ["design", *common, "--method", "zv", "--k", "0.5", "--k1", "70", "--k2", "1"]
    assert main([*argv, "--out", str(tmp_path / "b")]) == 0
    assert _strict_json(capsys.readouterr().out)["gains"] == [0.5, 70.0, 1.0]
    for bad in (["--k", "0.5"], ["--k", "0.5", "--k1", "70", "--k2", "1"], ["--k1-bounds", "5:1"]):
        with pytest.raises(SystemExit) if "--k1-bounds" in bad else _nullcontext():
            assert main(["design", *bad]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and "--k" in err[0]


def _nullcontext():
    import contextlib

    return contextlib.nullcontext()
