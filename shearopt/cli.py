"""The ``shearopt`` command line. Every error is one line on stderr and exit code 2."""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from typing import NoReturn

import numpy as np

from .params import ArmParams, Gains

__all__ = ["main"]


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> NoReturn:  # one line, exit 2
        sys.stderr.write(f"shearopt: error: {message}\n")
        raise SystemExit(2)


def _add_params(
    p: argparse.ArgumentParser, gains: tuple[float, float, float] = (0.85, 79.2, 0.5)
) -> None:
    d = ArmParams.paper()
    g = p.add_argument_group("gains")
    g.add_argument(
        "--k", type=float, default=gains[0], help="shear gain [V m^2] (default %(default)s)"
    )
    g.add_argument("--k1", type=float, default=gains[1], help="P gain [V/m] (default %(default)s)")
    g.add_argument(
        "--k2", type=float, default=gains[2], help="I gain [V/(m s)] (default %(default)s)"
    )
    a = p.add_argument_group("arm (paper defaults)")
    a.add_argument("--alpha", type=float, default=d.alpha, help="EI/(rho A) [N m^3/kg]")
    a.add_argument("--length", type=float, default=d.length, help="arm length [m]")
    a.add_argument("--servo-gain", type=float, default=d.servo_gain, help="p/k_f [m/(s V)]")
    a.add_argument("--gauge-spacing", type=float, default=d.gauge_spacing, help="epsilon [m]")
    a.add_argument("--sample-time", type=float, default=d.sample_time, help="sampling period [s]")
    a.add_argument("--sensor", default=d.sensor, help="point | gauges")
    a.add_argument("--controller", default=d.controller, help="shear | strain | shear_rate")
    a.add_argument("--motor", default=d.motor, help="velocity | torque")
    a.add_argument("--motor-lag", type=float, default=d.motor_lag, help="drive time constant [s]")
    a.add_argument("--damping-ratio", type=float, default=d.damping_ratio, help="modal damping [-]")
    a.add_argument("--payload-ratio", type=float, default=d.payload_ratio, help="tip/beam mass [-]")
    a.add_argument("--voltage-limit", type=float, default=None, help="|V| limit [V]")
    p.add_argument("--json", action="store_true", help="print JSON instead of a table")


def _params(ns: argparse.Namespace) -> tuple[ArmParams, Gains]:
    params = ArmParams(
        alpha=ns.alpha,
        length=ns.length,
        servo_gain=ns.servo_gain,
        gauge_spacing=ns.gauge_spacing,
        sample_time=ns.sample_time,
        sensor=ns.sensor,
        controller=ns.controller,
        motor=ns.motor,
        motor_lag=ns.motor_lag,
        damping_ratio=ns.damping_ratio,
        payload_ratio=ns.payload_ratio,
        voltage_limit=ns.voltage_limit,
    )
    return params, Gains(ns.k, ns.k1, ns.k2)


def _cmd_spectrum(ns: argparse.Namespace) -> int:
    from .exact import exact_spectrum
    from .model import ModalModel

    params, gains = _params(ns)
    modal = ModalModel(params, n_modes=ns.n_modes, residual=not ns.plain).eigenvalues(gains)
    rows = []
    exact = None
    if params.damping_ratio == 0:
        exact = exact_spectrum(params, gains, omega_max=ns.omega_max).eigenvalues
    ev = exact if exact is not None else modal
    ev = ev[(ev.imag >= 0) & (np.abs(ev.imag) <= ns.omega_max)]
    ev = ev[np.lexsort((ev.real, ev.imag))]
    for lam in ev:
        wn = abs(lam)
        zeta = -lam.real / wn if wn > 0 else float("nan")
        near = modal[np.argmin(np.abs(modal - lam))]
        rows.append(
            {
                "re": float(lam.real),
                "im": float(lam.imag),
                "zeta": float(zeta),
                "modal_re": float(near.real),
                "modal_im": float(near.imag),
                "modal_relerr": float(abs(near - lam) / max(abs(lam), 1e-300)),
            }
        )
    src = (
        "exact (characteristic function)" if exact is not None else "modal (damped: no exact form)"
    )
    if ns.json:
        print(json.dumps({"source": src, "n_modes": ns.n_modes, "eigenvalues": rows}, indent=2))
        return 0
    print(f"closed-loop eigenvalues, Im >= 0, |Im| <= {ns.omega_max:g} rad/s; {src}")
    print(
        f"gains k={gains.k:g} V m^2, k1={gains.k1:g} V/m, k2={gains.k2:g} V/(m s); modal N={ns.n_modes}"
    )
    print(f"{'Re [1/s]':>16} {'Im [rad/s]':>14} {'zeta [-]':>10} {'modal rel.err':>14}")
    for r in rows:
        print(f"{r['re']:16.8g} {r['im']:14.8g} {r['zeta']:10.4g} {r['modal_relerr']:14.3e}")
    return 0


def _cmd_bounds(ns: argparse.Namespace) -> int:
    from .bounds import paper_bounds

    params, gains = _params(ns)
    rep = paper_bounds(params, gains)
    if ns.json:
        print(json.dumps(rep.to_dict(), indent=2))
        return 0
    print(f"paper conditions (17)-(18) at k={gains.k:g}, k1={gains.k1:g}, k2={gains.k2:g}")
    print(
        f"{'lambda1 [rad^2/s^2]':>22} {'k2 < [V/(m s)]':>16} {'k1 > [V/m]':>12} {'k1 < [V/m]':>12} holds"
    )
    for name, chk in (("computed", rep.computed), ("quoted", rep.quoted)):
        print(
            f"{chk.lambda1:14.6g} {name:>8} {chk.k2_max:16.6g} {chk.k1_min:12.4g} {chk.k1_max:12.6g} {chk.holds}"
        )
    print(
        f"computed lambda1 / quoted 246.74 = {rep.lambda1_ratio:.4f} (the quoted value is 25 pi^2)"
    )
    return 0


def _build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="shearopt", description="Shear force feedback of flexible robot arms.")
    from . import __version__

    parser.add_argument("--version", action="version", version=f"shearopt {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    sp = sub.add_parser("spectrum", help="closed-loop eigenvalues, exact and modal")
    _add_params(sp)
    sp.add_argument("--omega-max", type=float, default=1e4, help="max |Im| [rad/s]")
    sp.add_argument("--n-modes", type=int, default=16, help="modal model size N")
    sp.add_argument("--plain", action="store_true", help="plain truncated shear series")
    sp.set_defaults(func=_cmd_spectrum)
    bp = sub.add_parser("bounds", help="the paper's sufficient conditions (17)-(18)")
    _add_params(bp)
    bp.set_defaults(func=_cmd_bounds)
    from . import cli_extra

    cli_extra.register(sub, _add_params, _params)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = _build_parser()
    ns = parser.parse_args(argv)
    try:
        return int(ns.func(ns))
    except (ValueError, RuntimeError, OSError) as exc:
        sys.stderr.write(f"shearopt: error: {exc}\n")
        return 2
    except KeyboardInterrupt:
        sys.stderr.write("shearopt: interrupted\n")
        return 130
