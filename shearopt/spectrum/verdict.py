"""The exponential-stability verdict of the closed-loop PDE without its spectrum.

A stable loop has no zero of F in the half plane Re s >= -margin. Inside the strip
|Im s| <= omega_max that is one argument-principle count over the box
[-margin, R] x [-omega_max, omega_max] (R the proven far-field radius: no zero lies
right of it); beyond the strip the tail law of the high modes answers. So

* a zero in [margin, R] x [-omega_max, omega_max]: **unstable** (growth rate at
  least margin);
* else, no zero in [-margin, margin] x [-omega_max, omega_max] and tail sup
  < -tolerance: **exponentially stable**, with decay rate at least
  min(margin, -tail sup);

  each decided by one or two counts (and one tail law) instead of a spectrum (root
  finding from guesses, then a count);
* anything else (a zero in the strip, a tail at or above zero, a count that does not
  close, a Kelvin-Voigt accumulation point inside the box): the full
  :func:`~shearopt.spectrum.exact.exact_spectrum` decides, so the verdict is the one
  the spectrum gives. (Where the spectrum itself fails, on a contour far left in the
  stable half plane, the counts may still answer: they never look there.)

The two agree by construction where the shortcut answers: the spectrum's verdict is
'exponentially stable' iff its decay rate exceeds the tolerance (1e-9 1/s), and every
zero left of -margin decays faster than margin. Checked against the full spectra in
tests/test_spectrum.py::test_counted_verdict_equals_the_spectrum_verdict.
"""

from __future__ import annotations

import numpy as np

from .. import _validate as check
from ..params import ArmParams, Gains
from .asymptotics import chain, far_field_radius
from .characteristic import Loop
from .exact import _count, _tail, exact_spectrum
from .result import DEFAULT_TOLERANCE

__all__ = ["exact_verdict"]


def exact_verdict(
    params: ArmParams, gains: Gains, omega_max: float = 1.0e4, margin: float = 1e-3
) -> str:
    """The verdict of :func:`~shearopt.spectrum.exact.exact_spectrum` (same arguments),
    'exponentially stable' decided by counting alone where it can be.

    Parameters
    ----------
    params : ArmParams
        The arm and loop (no modal damping).
    gains : Gains
        (k [V m^2], k1 [V/m], k2 [V/(m s)]).
    omega_max : float
        Half-height of the strip counted; the tail law covers the rest. Raised to 5 %
        above the third mode when below it (the tail law starts there). [rad s^-1]
    margin : float
        Half-width of the strip around the imaginary axis where a zero sends the
        point to the full spectrum. [s^-1]

    Returns
    -------
    str
        'exponentially stable', 'not exponentially stable', 'unstable' or 'undecided'.
    """
    omega_max = check.real("omega_max", omega_max, "rad s^-1", lo=0.0, lo_open=True)
    margin = check.real("margin", margin, "s^-1", lo=0.0, lo_open=True)
    if not isinstance(params, ArmParams):
        raise ValueError("params must be an ArmParams")
    gains = Gains.of(gains)
    loop = Loop.of(params, gains)
    # The tail law starts at the third mode: a strip below it would leave the modes in
    # between to neither method. It is raised to 5 % above the third mode's chain value.
    s3 = chain(loop, np.array([3.0]))[0]
    if np.isfinite(s3):
        omega_max = max(omega_max, 1.05 * abs(float(s3.imag)))
    if not (loop.eta > 0 and -1.0 / loop.eta >= -margin):
        try:
            ff = far_field_radius(loop, omega_max)
            if ff.radius > margin:
                right = _count(loop, (margin, ff.radius, -omega_max, omega_max), None)
                if right > 0:
                    return "unstable"  # a zero with Re s >= margin
                near = _count(loop, (-margin, margin, -omega_max, omega_max), None)
                if near == 0:
                    tl = _tail(loop, params, omega_max)
                    if tl.sup_beyond < -DEFAULT_TOLERANCE:
                        return "exponentially stable"
        except RuntimeError:  # a zero on the contour, a count that does not close
            pass
    return str(exact_spectrum(params, gains, omega_max=omega_max).verdict)
