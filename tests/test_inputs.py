"""Wrong inputs at the public entry points.

Each row is (callable, bad keyword arguments, expected exception, a word the message
must contain): the call must raise that exception, early, with a message naming the
parameter, never a traceback from inside numpy or a silent wrong answer. The rows
were found by probing ``shearopt.__all__`` and the main entry points with strings,
None, lists where scalars go, complex numbers, bools where a number goes, nan/inf,
negative sizes, 2-d arrays and wrong-length tuples.

A wrong *type* raises ``shearopt._validate.InputTypeError``, a TypeError and a
ValueError at once, so those rows ask for TypeError; a value out of range asks for
ValueError.
"""

from __future__ import annotations

import functools
import math

import numpy as np
import pytest

from shearopt import ArmParams, Gains
from shearopt._validate import InputTypeError
from shearopt.bounds import bounds_hold, paper_bounds
from shearopt.convergence import modal_convergence
from shearopt.design.certificate import certify
from shearopt.design.filter import ShearFilter
from shearopt.design.gains import optimize_gains
from shearopt.design.motion import design_motion
from shearopt.design.shapers import grid_shaper, shaper
from shearopt.design.shaping import shape_reference
from shearopt.design.spec import DesignSpec
from shearopt.fem import FEMModel
from shearopt.metrics import residual_vibration, step_info, tracking_error
from shearopt.modes import cantilever_modes, cantilever_roots, first_eigenvalue, static_deflection
from shearopt.references import (
    Astroid,
    Circle,
    DiscreteReference,
    FunctionReference,
    SampledReference,
    SetPoint,
    as_reference,
)
from shearopt.sampled import critical_damping, sampled_loop, scan_shear_gain
from shearopt.simulation import simulate
from shearopt.spectrum.characteristic import characteristic_function, eigenfunction

NAN, INF = math.nan, math.inf
P = ArmParams.paper()
G = Gains.paper_set_point()
T = np.linspace(0.0, 1.0, 101)
Y = 1.0 - np.exp(-5.0 * T)
ANY = (TypeError, ValueError)

#: wrong types for a real scalar, and values of the right type that no real scalar may take
WRONG_REAL = {"str": "0.1", "none": None, "list": [0.1], "complex": 1j, "bool": True}
WRONG_REAL_2D = {**WRONG_REAL, "2d": np.array([[0.1]])}
NONFINITE = {"nan": NAN, "inf": INF}
#: the same where None is the valid default
WRONG_OPTIONAL = {k: v for k, v in WRONG_REAL.items() if v is not None}
WRONG_INT = {"str": "3", "none": None, "list": [3], "bool": True, "2d": np.array([[3]])}
WRONG_BOOL = {"str": "yes", "none": None, "int": 2, "list": [True]}


def part(fn, **base):
    """``fn`` with valid arguments ``base``; a row's kwargs replace some of them."""
    return functools.partial(fn, **base)


def expand(fn, name, values, exc, word=None, marks=()):
    """One row per bad value of parameter ``name``."""
    return [
        pytest.param(fn, {name: v}, exc, word or name, marks=marks, id=f"{_label(fn)}-{name}-{k}")
        for k, v in values.items()
    ]


def _label(fn):
    f = fn.func if isinstance(fn, functools.partial) else fn
    return getattr(f, "__qualname__", getattr(f, "__name__", "call"))


def reals(fn, name, unit_word=None, *, finite=True, optional=False, marks=()):
    """Rows for a real scalar: wrong types (TypeError), then nan/inf (ValueError);
    None is left out where it is the valid default (``optional``)."""
    wrong = {k: v for k, v in WRONG_REAL_2D.items() if not (optional and v is None)}
    rows = expand(fn, name, wrong, TypeError, unit_word, marks)
    if finite:
        rows += expand(fn, name, NONFINITE, ValueError, unit_word, marks)
    return rows


def ints(fn, name, *, marks=()):
    return expand(fn, name, WRONG_INT, TypeError, name, marks) + expand(
        fn, name, {"fraction": 2.5, "negative": -1}, ValueError, name, marks
    )


def bools(fn, name, *, marks=()):
    return expand(fn, name, WRONG_BOOL, TypeError, name, marks)


# ---- params ---------------------------------------------------------------------------

ROWS = []
for _f in (
    "alpha",
    "length",
    "servo_gain",
    "gauge_spacing",
    "sample_time",
    "motor_lag",
    "damping_ratio",
    "payload_ratio",
    "viscous_damping",
    "kelvin_voigt",
    "input_delay",
):
    ROWS += reals(ArmParams, _f)
ROWS += expand(ArmParams, "voltage_limit", {**WRONG_OPTIONAL, **NONFINITE}, ValueError)
for _f in ("sensor", "controller", "motor"):
    ROWS += expand(ArmParams, _f, {"none": None, "int": 1, "list": ["point"]}, TypeError)
    ROWS += expand(ArmParams, _f, {"unknown": "laser"}, ValueError)
for _f in ("k", "k1", "k2"):
    ROWS += reals(part(Gains, k=0.5), _f)


# Gains.of takes one positional argument: rows call it through a keyword wrapper
def gains_of(value):
    return Gains.of(value)


ROWS += expand(
    gains_of,
    "value",
    {
        "digits": "123",
        "bytes": b"123",
        "none": None,
        "scalar": 1.0,
        "two": [1.0, 2.0],
        "four": [1.0, 2.0, 3.0, 4.0],
        "2d": np.array([[1.0, 2.0, 3.0]]),
        "unknown_key": {"kk": 1.0},
        "set": {1.0, 2.0, 3.0},
    },
    TypeError,
    "gains",
)
ROWS += expand(gains_of, "value", {"bad_entry": {"k": "x"}}, TypeError, "k")

# ---- design options -------------------------------------------------------------------

for _f, _u in (
    ("band", "[-]"),
    ("tip_overshoot", "[-]"),
    ("cart_overshoot", "[-]"),
    ("rho_max", "[-]"),
    ("voltage_limit", "[V]"),
    ("t_final", "[s]"),
):
    ROWS += reals(DesignSpec, _f)
    ROWS += expand(DesignSpec, _f, {"negative": -0.5}, ValueError, _u)
ROWS += expand(DesignSpec, "rho_max", {"one": 1.0}, ValueError)
for _f, _u in (("k_bounds", "V m^2"), ("k1_bounds", "V m^-1"), ("k2_bounds", "V m^-1 s^-1")):
    ROWS += expand(
        DesignSpec,
        _f,
        {
            "digits": "12",
            "bytes": b"12",
            "none": None,
            "scalar": 1.0,
            "one": (1.0,),
            "three": (1.0, 2.0, 3.0),
            "complex": (1j, 2.0),
            "bool": (True, 2.0),
            "2d": np.array([[0.0, 1.0]]),
            "dict": {0.0: 1.0, 1.0: 2.0},
        },
        TypeError,
    )
    ROWS += expand(
        DesignSpec,
        _f,
        {"nan": (NAN, 1.0), "reversed": (2.0, 1.0), "empty_box": (1.0, 1.0)},
        ValueError,
    )
    ROWS += expand(DesignSpec, _f, {"unit": "12"}, TypeError, _u)

_certify = part(certify, a_cl=np.diag([0.5, 0.2]), rho=0.9)
ROWS += expand(_certify, "a_cl", {"str": "x", "none": None, "complex": np.eye(2) * 1j}, TypeError)
ROWS += expand(
    _certify, "a_cl", {"scalar": 1.0, "1d": np.ones(3), "rect": np.ones((2, 3))}, ValueError
)
ROWS += reals(_certify, "rho")
ROWS += expand(_certify, "rho", {"zero": 0.0}, ValueError)
ROWS += expand(_certify, "method", {"none": None, "int": 1}, TypeError)

_shaper = part(shaper, name="zv", omega=10.0, zeta=0.01)
ROWS += expand(_shaper, "name", {"none": None, "int": 1}, TypeError, "shaper")
ROWS += expand(_shaper, "name", {"unknown": "zz"}, ValueError, "shaper")
ROWS += reals(_shaper, "omega") + reals(_shaper, "zeta")
ROWS += expand(_shaper, "zeta", {"one": 1.0, "negative": -0.1}, ValueError)
_grid_shaper = part(grid_shaper, name="zv", omega=10.0, zeta=0.01, sample_time=0.008)
ROWS += reals(_grid_shaper, "sample_time") + ints(_grid_shaper, "max_samples")
ROWS += expand(_grid_shaper, "name", {"unknown": "x"}, ValueError, "shaper")
_reference = part(shaper("zv", 10.0, 0.01).reference, target=0.1, sample_time=0.008, n=100)
ROWS += reals(_reference, "target") + reals(_reference, "sample_time") + reals(_reference, "ramp")
ROWS += ints(_reference, "n")

_filter = part(ShearFilter, b=(1.0, 0.0, 0.0), a=(1.0, 0.0, 0.0))
ROWS += expand(
    _filter,
    "b",
    {"digits": "123", "none": None, "complex": (1j, 0.0, 0.0), "bool": (True, 0, 0)},
    TypeError,
)
ROWS += expand(_filter, "b", {"two": (1.0, 0.0), "four": (1.0, 0.0, 0.0, 0.0)}, ValueError)
ROWS += expand(_filter, "a", {"digits": "123", "none": None}, TypeError)
_poles = part(ShearFilter.from_poles_zeros, r_pole=0.5, th_pole=0.1, r_zero=0.5, th_zero=0.2)
for _f in ("r_pole", "th_pole", "r_zero", "th_zero"):
    ROWS += reals(_poles, _f)

_shape = part(shape_reference, params=P, gains=G, n_modes=2)
ROWS += expand(_shape, "params", {"none": None, "str": "paper"}, TypeError)
ROWS += expand(_shape, "gains", {"digits": "123", "none": None}, TypeError)
ROWS += reals(_shape, "sample_time") + reals(_shape, "target") + reals(_shape, "horizon")
ROWS += ints(_shape, "n_modes") + ints(_shape, "rounds") + ints(_shape, "per_round")
ROWS += expand(_shape, "target", {"zero": 0.0}, ValueError)
ROWS += expand(_shape, "spec", {"str": "x", "int": 1}, TypeError)
ROWS += expand(_shape, "scenarios", {"str": "x", "int": 1, "list_of_int": [1]}, TypeError)
ROWS += expand(_shape, "check", {"str": "x", "int": 1}, TypeError)
ROWS += expand(_shape, "shear_filter", {"str": "x"}, TypeError)

_motion = part(design_motion, quick=True, n_modes=2)
ROWS += expand(_motion, "params", {"str": "x", "int": 1}, TypeError)
ROWS += expand(_motion, "method", {"none": None, "int": 1}, TypeError)
ROWS += expand(_motion, "method", {"unknown": "best"}, ValueError)
ROWS += expand(_motion, "scenarios", {"str": "x", "int": 1}, TypeError)
ROWS += expand(_motion, "spec", {"str": "x", "int": 1}, TypeError)
ROWS += expand(_motion, "gains", {"digits": "123", "scalar": 1.0}, TypeError)
ROWS += reals(_motion, "sample_time") + reals(_motion, "target")
ROWS += expand(_motion, "rho_max", {**WRONG_OPTIONAL, **NONFINITE}, ValueError)
ROWS += expand(_motion, "rho_max", {"above_one": 2.0}, ValueError)
ROWS += expand(_motion, "horizon", {**WRONG_OPTIONAL, "nan": NAN, "negative": -1.0}, ValueError)
for _f in ("n_modes", "n_random", "n_validation", "fem_elements"):
    ROWS += ints(_motion, _f)
ROWS += expand(_motion, "seed", {"str": "a", "fraction": 1.5, "negative": -1}, ValueError)
for _f in ("quick", "progress", "shaper_grid"):
    ROWS += bools(_motion, _f)

_gains = part(optimize_gains, n_modes=2, grid=2, iterations=1, starts=1)
ROWS += expand(_gains, "params", {"str": "x"}, TypeError)
ROWS += expand(_gains, "spec", {"str": "x"}, TypeError)
ROWS += expand(_gains, "start_gains", {"digits": "123", "scalar": 1.0}, TypeError)
ROWS += expand(_gains, "objective", {"none": None, "int": 1}, TypeError)
ROWS += expand(_gains, "objective", {"unknown": "fastest"}, ValueError)
ROWS += expand(_gains, "scenarios", {"str": "x", "list_of_int": [1]}, TypeError)
ROWS += reals(_gains, "sample_time")
for _f in ("n_modes", "starts", "grid"):
    ROWS += ints(_gains, _f)
ROWS += expand(_gains, "iterations", WRONG_INT, TypeError)
ROWS += expand(_gains, "seed", {"str": "a", "fraction": 1.5}, ValueError)
ROWS += bools(_gains, "polish")

# ---- references -----------------------------------------------------------------------

ROWS += reals(SetPoint, "value")
for _cls in (Circle, Astroid):
    ROWS += reals(_cls, "radius") + reals(_cls, "period")
    ROWS += expand(_cls, "radius", {"zero": 0.0}, ValueError)
    ROWS += expand(_cls, "axis", {"none": None, "int": 1}, TypeError)
    ROWS += expand(_cls, "axis", {"z": "z"}, ValueError)
_sampled_ref = part(SampledReference, t=[0.0, 1.0, 2.0], x=[0.0, 1.0, 2.0])
ROWS += expand(_sampled_ref, "t", {"str": "abc", "none": None, "complex": [0, 1j, 2]}, TypeError)
ROWS += expand(
    _sampled_ref,
    "t",
    {"scalar": 1.0, "2d": [[0, 1, 2]], "decreasing": [0, 2, 1], "nan": [0, NAN, 2]},
    ValueError,
)
ROWS += expand(_sampled_ref, "x", {"str": "abc", "none": None, "complex": [0, 1j, 2]}, TypeError)
ROWS += expand(_sampled_ref, "x", {"short": [0.0, 1.0]}, ValueError)
_discrete = part(DiscreteReference, sample_time=0.01, values=[0.0, 1.0, 2.0])
ROWS += reals(_discrete, "sample_time")
ROWS += expand(_discrete, "values", {"str": "abc", "none": None, "complex": [1j]}, TypeError)
ROWS += expand(_discrete, "values", {"2d": [[0, 1]], "empty": [], "nan": [NAN]}, ValueError)
_function = part(FunctionReference, fun=np.sin)
ROWS += expand(_function, "fun", {"str": "x", "none": None, "number": 1.0}, TypeError)
ROWS += expand(_function, "dfun", {"str": "x", "number": 1.0}, TypeError)
ROWS += expand(_function, "ddfun", {"str": "x", "number": 1.0}, TypeError)
ROWS += expand(
    as_reference,
    "ref",
    {
        "str": "0.1",
        "list": [0.1],
        "complex": 1j,
        "bool": True,
        "none": None,
        "2d": np.array([[0.1]]),
    },
    TypeError,
    "reference",
)
ROWS += expand(as_reference, "ref", NONFINITE, ValueError, "reference")

# ---- metrics --------------------------------------------------------------------------

_step = part(step_info, t=T, y=Y)
ROWS += expand(_step, "t", {"str": "abc", "none": None, "complex": T + 1j}, TypeError)
ROWS += expand(
    _step,
    "t",
    {
        "scalar": 1.0,
        "decreasing": T[::-1],
        "repeated": np.r_[T[:50], T[:51]],
        "2d": T.reshape(1, -1),
        "nan": np.r_[NAN, T[1:]],
    },
    ValueError,
)
ROWS += expand(_step, "y", {"str": "abc", "none": None, "complex": Y + 1j}, TypeError)
ROWS += expand(_step, "y", {"short": Y[:-1], "scalar": 1.0}, ValueError)
ROWS += expand(_step, "final", {"str": "1", "list": [1.0], "complex": 1j, "bool": True}, TypeError)
ROWS += expand(_step, "final", NONFINITE, ValueError)
ROWS += reals(_step, "settling_threshold")
ROWS += expand(_step, "settling_threshold", {"zero": 0.0, "one": 1.0}, ValueError)
ROWS += expand(
    _step,
    "rise_limits",
    {
        "digits": "12",
        "none": None,
        "scalar": 0.5,
        "one": (0.1,),
        "three": (0.1, 0.5, 0.9),
        "complex": (0.1, 1j),
    },
    TypeError,
)
ROWS += expand(
    _step,
    "rise_limits",
    {"reversed": (0.9, 0.1), "nan": (NAN, 0.9), "negative": (-0.1, 0.9), "above_one": (0.1, 1.5)},
    ValueError,
)
_residual = part(residual_vibration, t=T, deflection=Y, after=0.5)
ROWS += expand(_residual, "t", {"str": "abc", "none": None}, TypeError)
ROWS += expand(_residual, "deflection", {"str": "abc", "none": None}, TypeError)
ROWS += expand(_residual, "deflection", {"short": Y[:-1]}, ValueError)
ROWS += reals(_residual, "after")
_tracking = part(tracking_error, t=T, y=Y, yd=Y)
ROWS += expand(_tracking, "t", {"str": "abc", "none": None}, TypeError)
ROWS += expand(_tracking, "t", {"short": T[:-1]}, ValueError, "shape")
ROWS += expand(_tracking, "y", {"str": "abc", "none": None}, TypeError)
ROWS += expand(_tracking, "yd", {"str": "abc"}, TypeError)
ROWS += expand(_tracking, "yd", {"short": Y[:-1]}, ValueError)
ROWS += reals(_tracking, "after")
ROWS += expand(_tracking, "after", {"beyond": 2.0}, ValueError)

# ---- modes, bounds, convergence, characteristic function ----------------------------

_modes = part(cantilever_modes, params=P, n_modes=3)
ROWS += expand(_modes, "params", {"none": None, "str": "x"}, TypeError)
ROWS += ints(_modes, "n_modes") + ints(_modes, "tail_modes") + bools(_modes, "residual")
ROWS += ints(part(cantilever_roots, n_modes=3), "n_modes")
ROWS += reals(part(cantilever_roots, n_modes=3), "payload_ratio")
_static = part(static_deflection, params=P, r=0.3)
ROWS += expand(_static, "r", {"str": "abc", "none": None, "complex": 1j}, TypeError)
ROWS += expand(_static, "r", {"nan": NAN, "negative": -1.0, "beyond": 2.0}, ValueError)
ROWS += ints(_static, "derivative")
ROWS += expand(_static, "derivative", {"four": 4}, ValueError)
ROWS += expand(first_eigenvalue, "params", {"none": None, "str": "x"}, TypeError)
_bounds = part(paper_bounds, params=P, gains=G)
ROWS += expand(_bounds, "params", {"none": None, "str": "x"}, TypeError)
ROWS += expand(_bounds, "gains", {"digits": "123", "none": None, "scalar": 1.0}, TypeError)
_hold = part(bounds_hold, params=P, k=[0.5, 0.85], k1=79.2, k2=0.5)
ROWS += expand(_hold, "k", {"str": "abc", "none": None}, TypeError)
ROWS += expand(_hold, "k1", {"mismatch": [1.0, 2.0, 3.0]}, ValueError)
ROWS += expand(_hold, "lambda1", {"str": "1", "negative": -1.0}, ValueError)
_conv = part(modal_convergence, params=P, gains=G, ns=(4, 8), n_eig=1)
ROWS += expand(_conv, "gains", {"digits": "123", "none": None}, TypeError)
ROWS += expand(
    _conv,
    "ns",
    {"digits": "48", "none": None, "scalar": 4, "nested": [[4, 8]], "bool": [True, 4]},
    TypeError,
)
ROWS += expand(_conv, "ns", {"negative": [4, -1], "fraction": [4, 2.5], "one": [4]}, ValueError)
ROWS += ints(_conv, "n_eig")
ROWS += reals(_conv, "floor")
_char = part(characteristic_function, params=P, gains=G, s=1j)
ROWS += expand(_char, "params", {"none": None, "str": "x"}, TypeError)
ROWS += expand(_char, "gains", {"digits": "123", "none": None}, TypeError)
ROWS += expand(_char, "s", {"str": "abc", "none": None}, TypeError)
ROWS += expand(_char, "s", {"nan": NAN}, ValueError)
_eigf = part(eigenfunction, params=P, gains=G, s=1j)
ROWS += expand(_eigf, "gains", {"digits": "123"}, TypeError)
ROWS += expand(_eigf, "s", {"str": "abc", "none": None}, TypeError)
ROWS += expand(_eigf, "s", {"nan": NAN, "array": [1j, 2j]}, ValueError)

# ---- sampled loop ---------------------------------------------------------------------

_loop = part(sampled_loop, params=P, n_modes=2)
ROWS += expand(_loop, "params", {"none": None}, TypeError)
ROWS += reals(_loop, "sample_time", optional=True) + ints(_loop, "n_modes")
ROWS += bools(_loop, "residual") + bools(_loop, "delay")
ROWS += expand(_loop, "model", {"str": "x"}, TypeError)
ROWS += expand(_loop, "plant", {"str": "x"}, TypeError)
_scan = part(scan_shear_gain, params=P, n_modes=2, n_grid=11, method="grid")
ROWS += (
    reals(_scan, "k1")
    + reals(_scan, "k2")
    + reals(_scan, "k_max")
    + reals(_scan, "sample_time", optional=True)
)
ROWS += ints(_scan, "n_modes") + ints(_scan, "n_grid") + bools(_scan, "residual")
ROWS += bools(_scan, "delay")
ROWS += expand(_scan, "method", {"none": None, "int": 1}, TypeError)
ROWS += expand(_scan, "method", {"unknown": "x"}, ValueError)
ROWS += expand(_scan, "loop", {"str": "x"}, TypeError)
_damping = part(critical_damping, params=P, gains=G, n_modes=2, tol=1e-2)
ROWS += expand(_damping, "gains", {"digits": "123", "none": None}, TypeError)
ROWS += (
    reals(_damping, "sample_time", optional=True)
    + reals(_damping, "zeta_max")
    + reals(_damping, "tol")
)
ROWS += ints(_damping, "n_modes")
ROWS += expand(_damping, "zeta_max", {"one": 1.0}, ValueError)

# ---- rows fixed after the probe (the finding and its one-line fix in each comment) ----


def _lazy(module, name):
    """A callable importing ``module.name`` when called (a module mid-edit elsewhere must
    not break the collection of the rows above)."""

    def call(**kwargs):
        import importlib

        return getattr(importlib.import_module(module), name)(**kwargs)

    call.__qualname__ = name
    return call


def _linearize(**kwargs):
    from shearopt.model import ModalModel

    return ModalModel(P, 2).linearize(G, **kwargs)


_exact = part(
    _lazy("shearopt.spectrum.exact", "exact_spectrum"), params=P, gains=G, omega_max=300.0
)
# exact.py: check_count = check.boolean("check_count", check_count); the same for tail
ROWS += expand(_exact, "check_count", {"str": "yes", "int": 2}, ANY)
ROWS += expand(_exact, "tail", {"str": "yes", "none": None}, ANY)
ROWS += expand(_exact, "gains", {"digits": "123"}, TypeError, "gains")
# model.py (ModalModel._point): x0 = check.array("x0", x0, "SI"), u0 likewise
ROWS += expand(_linearize, "x0", {"str": "a"}, ANY)
ROWS += expand(_linearize, "u0", {"str": "a"}, ANY)
_map = part(_lazy("shearopt.maps", "stability_map"), params=P, n_modes=2)
# maps/grid.py: progress = check.boolean("progress", progress)
ROWS += expand(_map, "progress", {"none": None, "str": "yes"}, ANY)
_labelled = part(
    _lazy("shearopt.maps.labelled", "exact_stable_map"),
    params=P,
    k=(0.5, 0.85),
    k1=(70.0, 79.2),
    k2=0.5,
    omega_max=300.0,
    n_omega=200,
    spectrum_omega_max=300.0,
)
ROWS += reals(_labelled, "spectrum_omega_max", "rad s^-1")
ROWS += expand(_labelled, "spectrum_omega_max", {"zero": 0.0, "negative": -1.0}, ValueError)
ROWS += ints(_labelled, "fallback_limit")
ROWS += expand(_labelled, "seed", WRONG_INT, TypeError)
ROWS += expand(_labelled, "seed", {"fraction": 1.5, "negative": -1}, ValueError)
_boundary = part(
    _lazy("shearopt.boundary", "stability_boundary"),
    params=P,
    fixed={"k2": 0.5},
    axes=("k", "k1"),
    omega_max=300.0,
    n_omega=200,
)
# boundary.py: fixed values check.real(name, val, _UNITS[name]); axes a tuple of two
# names; omega_max = check.real(..., positive=True); n_omega = check.integer(..., lo=2)
ROWS += expand(_boundary, "axes", {"none": None}, ANY)
# fixed in boundary.py meanwhile (uncommitted there when these rows were written)
ROWS += expand(_boundary, "fixed", {"str_value": {"k2": "0.5"}}, ANY, "k2")
ROWS += expand(_boundary, "fixed", {"none": None}, ANY)
ROWS += expand(_boundary, "omega_max", {"str": "0.1", "bool": True}, ANY)
ROWS += expand(_boundary, "n_omega", {"str": "3", "bool": True, "negative": -1}, ANY)
_pd = P.replace(motor_lag=0.002, viscous_damping=40.0)
_margin = part(_lazy("shearopt.delay", "delay_margin"), params=_pd, gains=G, omega_max=1e4)
_hf = part(_lazy("shearopt.delay", "high_frequency_gain"), params=_pd, gains=G)
# delay.py: check.instance("params", params, ArmParams) in both; stable = None or
# check.boolean("stable", stable)
ROWS += expand(_margin, "params", {"none": None}, ANY)
ROWS += expand(_margin, "stable", {"str": "yes", "int": 2}, ANY)
ROWS += expand(_hf, "params", {"none": None, "str": "x"}, ANY)


# ---- simulations ----------------------------------------------------------------------

_sim = part(simulate, params=P, gains=G, t_final=0.05, n_modes=2)
ROWS += expand(_sim, "params", {"none": None, "str": "x"}, TypeError)
ROWS += ints(_sim, "n_modes")
ROWS += expand(_sim, "n_modes", {"zero": 0, "huge": 100_000}, ValueError)
_sim_t = part(_sim, sample_time=0.008)  # noise, seed and delay act on the sampled loop
ROWS += reals(_sim_t, "noise", optional=True)
ROWS += expand(_sim_t, "noise", {"negative": -0.1}, ValueError, "[m^-2]")
ROWS += expand(_sim_t, "seed", {"str": "a", "list": [1], "bool": True}, TypeError)
ROWS += expand(_sim_t, "seed", {"fraction": 1.5, "negative": -1}, ValueError)
ROWS += bools(_sim_t, "delay")
ROWS += expand(_sim, "delay", {"none": None}, TypeError)
ROWS += expand(_sim, "model", {"str": "x", "params": P}, TypeError)
ROWS += expand(_sim_t, "plant", {"str": "x", "int": 1}, TypeError)
_fem = part(FEMModel, params=P, n_elements=4)
ROWS += expand(_fem, "params", {"none": None, "str": "x", "gains": G}, TypeError)
ROWS += ints(_fem, "n_elements")
ROWS += expand(_fem, "n_elements", {"zero": 0}, ValueError)


@pytest.mark.parametrize("fn,kwargs,exc,word", ROWS)
def test_wrong_input_names_the_parameter(fn, kwargs, exc, word):
    with pytest.raises(exc) as info:
        fn(**kwargs)
    assert word in str(info.value), str(info.value)


def test_wrong_types_are_both_type_and_value_errors():
    """``except ValueError`` around a call keeps catching a wrong type."""
    with pytest.raises(ValueError):
        Gains.of("123")
    assert issubclass(InputTypeError, TypeError) and issubclass(InputTypeError, ValueError)


# ---- numpy scalars and 0-d arrays are numbers -----------------------------------------


@pytest.mark.parametrize(
    "build,field,expected",
    [
        (lambda v: ArmParams(alpha=v), "alpha", 78.5),
        (lambda v: Gains(k=v), "k", 78.5),
        (lambda v: SetPoint(v), "value", 78.5),
        (lambda v: DesignSpec(t_final=v), "t_final", 78.5),
        (lambda v: Circle(radius=v), "radius", 78.5),
        (as_reference, "value", 78.5),
    ],
)
@pytest.mark.parametrize("kind", [np.float32, np.float64, np.array, np.int64])
def test_numpy_scalars_are_accepted_as_floats(build, field, expected, kind):
    value = kind(78) if kind is np.int64 else kind(78.5)
    got = getattr(build(value), field)
    assert type(got) is float
    assert got == (78.0 if kind is np.int64 else expected)


def test_numpy_integers_and_arrays_where_ints_and_pairs_go():
    assert cantilever_roots(np.int64(3)).shape == (3,)
    assert cantilever_roots(np.array(3)).shape == (3,)
    assert DesignSpec(k_bounds=np.array([0.5, 1.5])).k_bounds == (0.5, 1.5)
    assert DesignSpec(k_bounds=[np.float32(0.5), np.int64(2)]).k_bounds == (0.5, 2.0)
    assert Gains.of(np.array([0.85, 79.2, 0.5])) == Gains(0.85, 79.2, 0.5)
    assert Gains.of({"k": np.float32(0.5)}).k == 0.5
    assert cantilever_modes(P, np.int64(2), residual=np.bool_(False)).n_modes == 2
    info = step_info(T, Y, settling_threshold=np.float32(0.05), rise_limits=np.array([0.1, 0.9]))
    assert math.isfinite(info["RiseTime"])


# ---- the review's findings, and the metric they guard ---------------------------------


def test_review_gains_of_a_string_is_not_digits():
    with pytest.raises(TypeError, match="gains"):
        Gains.of("123")


def test_review_design_spec_bounds_of_a_string_is_not_digits():
    with pytest.raises(TypeError, match=r"k_bounds.*\[V m\^2\]"):
        DesignSpec(k_bounds="12")


@pytest.mark.parametrize(
    "kwargs,word",
    [
        ({"rise_limits": (0.9, 0.1)}, "rise_limits"),
        ({"t": T[::-1]}, "increasing"),
        ({"settling_threshold": NAN}, "settling_threshold"),
    ],
)
def test_review_step_info_refuses_what_gave_a_negative_or_nan_answer(kwargs, word):
    with pytest.raises(ValueError, match=word):
        step_info(**{"t": T, "y": Y, **kwargs})


def test_step_info_rise_time_of_a_first_order_lag():
    """y = 1 - exp(-t / tau): the 10-90 % rise time is tau ln 9 (the first samples at or
    above each level, so to within one sample dt)."""
    tau, dt = 0.2, 1e-3
    t = np.arange(0.0, 3.0, dt)
    info = step_info(t, 1.0 - np.exp(-t / tau), final=1.0)
    assert info["RiseTime"] == pytest.approx(tau * math.log(9.0), abs=dt)
    # settling into the 2 % band at tau ln 50
    assert info["SettlingTime"] == pytest.approx(tau * math.log(50.0), abs=dt)


def test_review_leftovers_name_the_parameter():
    """The wrong inputs the review of issue 21 still found: each gives one error naming
    the parameter (they were a raw unpacking error, pathlib's TypeError, a numpy error,
    accepted, or silently all-NaN)."""
    from shearopt.maps import stability_map
    from shearopt.maps.config import MapConfig
    from shearopt.metrics import step_info
    from shearopt.sampled import sampled_loop
    from shearopt.simulation import simulate
    from shearopt.validate import claims

    p = ArmParams.paper().replace(damping_ratio=0.01)
    cases = [
        (
            lambda: simulate(
                p, Gains(0.85, 79.2, 0.5), t_final=0.1, sample_time=0.008, shear_filter="x"
            ),
            "shear_filter",
        ),
        (lambda: stability_map(p, k=[0.5], k1=[79.2], k2=[0.5], store=5, progress=False), "store"),
        (lambda: sampled_loop(p, 0.008, 4).closed_loop("abc"), "gains"),
        (lambda: sampled_loop(p, 0.008, 4).closed_loop([1.0, 2.0]), "gains"),
        (lambda: claims(quick="x"), "quick"),
        (lambda: MapConfig(p, "16", True, None, False), "n_modes"),
        (lambda: step_info(np.linspace(0, 1, 11), np.linspace(0, 1, 11), final=0.0), "final"),
    ]
    for call, word in cases:
        with pytest.raises(ValueError, match=word):
            call()
