"""An independent discretization of the closed loop: cubic Hermite beam elements.

Nothing here uses mode shapes. The arm is meshed with ``n_elements`` equal
cubic Hermite elements (nodal deflection and slope), clamped at the cart
(root node removed), free or carrying the tip mass at the far end. In the
relative coordinates of the paper, M w_tt + D w_t + K w = -f x_tt with
consistent mass M (rho A = 1), stiffness K (alpha = EI / rho A) and load
f = M_full 1 (the rigid translation: the beam's and the tip mass's inertia).

Sensors, from the discrete equations of motion by the weak form with a rigid
test function (the variationally consistent, "reaction" way to read a
boundary force from a finite-element field):

* root shear, test function v = 1: alpha w'''(0) = f.w_tt + l (1 + mu) x_tt;
* root strain, v = r: alpha w''(0) = -(g.w_tt + (l^2/2 + mu l^2) x_tt),
  g = M_full rho with rho the rigid rotation about the root;
* the gauge strain w''(eps) from the element field.

With w_tt eliminated, a sensor reads s = a.w + b.w_t + gamma x_tt. The x_tt
term (the mass the clamped mesh cannot carry, O(h)) closes an algebraic loop
with an ideal velocity servo; it is solved exactly, which leaves the drive an
effective lag tau_h = c k gamma (a fast real eigenvalue -1/tau_h that goes to
minus infinity under refinement, like the PDE's fast real root moves out as
k shrinks).

Modal damping (the same model as the modal code: every mode of the relative
deflection gets the ratio zeta) is D = M Phi diag(2 zeta omega) Phi^T M with
the mesh's own mass-normalised eigenvectors Phi.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.linalg
import scipy.sparse as sp
import scipy.sparse.linalg
from numpy.typing import NDArray

from .params import ArmParams, Gains

__all__ = ["FEMModel", "FEMResponse", "fem_held_plant"]


def _hermite(xi: Any, h: float, derivative: int = 0) -> NDArray[Any]:
    """Cubic Hermite shape functions (w0, theta0, w1, theta1) on an element of length h at
    local coordinates xi in [0, 1], or their second derivatives in r; shape (4, len(xi))."""
    xi = np.asarray(xi, dtype=float)
    if derivative == 0:
        return np.stack(
            [
                1 - 3 * xi**2 + 2 * xi**3,
                h * (xi - 2 * xi**2 + xi**3),
                3 * xi**2 - 2 * xi**3,
                h * (-(xi**2) + xi**3),
            ]
        )
    if derivative == 2:
        return np.stack(
            [(-6 + 12 * xi) / h**2, (-4 + 6 * xi) / h, (6 - 12 * xi) / h**2, (-2 + 6 * xi) / h]
        )
    raise ValueError("derivative must be 0 or 2")


def _element(h: float, alpha: float) -> tuple[NDArray[Any], NDArray[Any], NDArray[Any]]:
    m = (h / 420.0) * np.array(
        [
            [156, 22 * h, 54, -13 * h],
            [22 * h, 4 * h * h, 13 * h, -3 * h * h],
            [54, 13 * h, 156, -22 * h],
            [-13 * h, -3 * h * h, -22 * h, 4 * h * h],
        ]
    )
    k = (alpha / h**3) * np.array(
        [
            [12, 6 * h, -12, 6 * h],
            [6 * h, 4 * h * h, -6 * h, 2 * h * h],
            [-12, -6 * h, 12, -6 * h],
            [6 * h, 2 * h * h, -6 * h, 4 * h * h],
        ]
    )
    f = np.array([h / 2, h * h / 12, h / 2, -h * h / 12])
    return m, k, f


@dataclass(frozen=True)
class FEMResponse:
    """Time response of the FEM closed loop on ``t`` [s]: cart ``x`` [m], ``tip``
    x + w(l) [m], ``deflection`` [m], ``shear`` (sensor) [m^-2], ``voltage`` [V],
    ``energy`` E(t) of the paper's (13) for y = w'' [m^-1 s^-2], and its boundary
    rate x_tt w_t'''(0) [m^-1 s^-3] (the identity dE/dt = x_tt y_t'(root))."""

    t: NDArray[Any]
    x: NDArray[Any]
    tip: NDArray[Any]
    deflection: NDArray[Any]
    shear: NDArray[Any]
    voltage: NDArray[Any]
    energy: NDArray[Any]
    energy_rate_boundary: NDArray[Any]


class FEMModel:
    """The closed loop (16) on a Hermite mesh.

    Parameters
    ----------
    params : ArmParams
        Arm and loop: sensor point or gauges, controller 'shear' or 'strain', ideal,
        lagged or torque drive, damping, payload. (The shear-rate controller is not
        discretized here.)
    n_elements : int
        Number of equal elements. [-]

    Examples
    --------
    >>> fem = FEMModel(ArmParams.paper(), 16)
    >>> ev = fem.eigenvalues(Gains.paper_set_point())
    >>> bool(np.max(ev.real) < 0)
    True
    """

    def __init__(self, params: ArmParams, n_elements: int = 64) -> None:
        if isinstance(n_elements, bool) or int(n_elements) != n_elements or n_elements < 1:
            raise ValueError(f"n_elements must be an integer >= 1 [-], got {n_elements!r}")
        if params.controller == "shear_rate":
            raise ValueError("FEMModel: controller='shear_rate' is not discretized; use ModalModel")
        self.params = params
        self.n_elements = int(n_elements)
        p = params
        ne = self.n_elements
        length, alpha = p.length, p.alpha
        h = length / ne
        ndof = 2 * (ne + 1)
        me, ke, fe = _element(h, alpha)
        rows, cols, mv, kv = [], [], [], []
        ffull = np.zeros(ndof)
        for e in range(ne):
            idx = np.arange(2 * e, 2 * e + 4)
            rows.append(np.repeat(idx, 4))
            cols.append(np.tile(idx, 4))
            mv.append(me.ravel())
            kv.append(ke.ravel())
            ffull[idx] += fe
        r_, c_ = np.concatenate(rows), np.concatenate(cols)
        mfull = sp.coo_matrix((np.concatenate(mv), (r_, c_)), shape=(ndof, ndof)).tocsr()
        kfull = sp.coo_matrix((np.concatenate(kv), (r_, c_)), shape=(ndof, ndof)).tocsr()
        m_tip = p.payload_ratio * length
        mfull = mfull + sp.csr_matrix(([m_tip], ([ndof - 2], [ndof - 2])), shape=(ndof, ndof))
        self.M_full, self.K_full = mfull, kfull
        free = np.arange(2, ndof)
        self.free = free
        self.M = mfull[free][:, free].tocsc()
        self.K = kfull[free][:, free].tocsc()
        nodes = np.linspace(0.0, length, ne + 1)
        self.nodes = nodes
        one = np.zeros(ndof)
        one[0::2] = 1.0
        rot = np.zeros(ndof)
        rot[0::2] = nodes
        rot[1::2] = 1.0
        self.f = (mfull @ one)[free]  # load of a unit cart acceleration, = M_full 1
        g_rot = (mfull @ rot)[free]
        self.total_mass = float(one @ (mfull @ one))  # l (1 + mu)
        self.first_moment = float(rot @ (mfull @ one))  # l^2/2 + mu l^2
        self._g_rot = g_rot
        self._h = h
        self._modes: tuple[NDArray[Any], NDArray[Any]] | None = None

    # -- building blocks ------------------------------------------------------
    @property
    def n_dof(self) -> int:
        return int(self.free.size)

    def structural_modes(self) -> tuple[NDArray[Any], NDArray[Any]]:
        """Frequencies [rad/s] and mass-normalised vectors of the clamped mesh (dense
        generalized symmetric eigenproblem K phi = omega^2 M phi)."""
        if self._modes is None:
            w2, phi = scipy.linalg.eigh(self.K.toarray(), self.M.toarray())
            self._modes = (np.sqrt(np.maximum(w2, 0.0)), phi)
        return self._modes

    def _moment_vector(self, eps: float) -> tuple[NDArray[Any], float]:
        """(g, G) with alpha w''(eps) = -(g . w_tt + G x_tt): the moment balance of the part
        of the arm beyond eps, int_eps^l (r - eps)(w_tt + x_tt) dr + tip mass, integrated
        exactly over the element field (6-point Gauss per element piece)."""
        ne, h, length = self.n_elements, self._h, self.params.length
        xg, wg = np.polynomial.legendre.leggauss(6)
        full = np.zeros(2 * (ne + 1))
        for e in range(ne):
            a, b = max(e * h, eps), (e + 1) * h
            if b <= a:
                continue
            r = a + 0.5 * (b - a) * (xg + 1)
            xi = (r - e * h) / h
            n = _hermite(xi, h)
            full[2 * e : 2 * e + 4] += (n * ((r - eps) * wg * 0.5 * (b - a))).sum(axis=1)
        m_tip = self.params.payload_ratio * length
        full[-2] += m_tip * (length - eps)
        big = 0.5 * (length - eps) ** 2 + m_tip * (length - eps)
        return full[self.free], float(big)

    def _field_row(self, r: float, derivative: int) -> NDArray[Any]:
        """Row giving d^j w / dr^j (r) from the nodal values (free DOFs)."""
        ne, h = self.n_elements, self._h
        e = min(int(r / h), ne - 1)
        full = np.zeros(2 * (ne + 1))
        full[2 * e : 2 * e + 4] = _hermite([(r - e * h) / h], h, derivative)[:, 0]
        return full[self.free]

    def sensors(self) -> dict[str, tuple[NDArray[Any], NDArray[Any], float]]:
        """Sensor readings in the mesh's modal coordinates eta (w = Phi eta):
        (a, b, gamma) with signal = a.eta + b.eta_t + gamma x_tt, for 'shear'
        (w'''(0)), 'strain' (w''(0)), 'gauges' ((w''(eps) - w''(0))/eps) and 'tip' (w(l))."""
        alpha = self.params.alpha
        om, phi = self.structural_modes()
        pf = phi.T @ self.f  # participation of the cart acceleration

        def from_test(
            g: NDArray[Any], big: float, sign: float
        ) -> tuple[NDArray[Any], NDArray[Any], float]:
            # The elastic reading: sign * alpha s = g . (w_tt + D w_t) + big x_tt (the balance
            # of inertia and damping forces beyond the station), with w_tt + D w_t =
            # Phi (eta_tt + 2 z om eta_t) = Phi (-om^2 eta - pf x_tt): no eta_t term.
            pg = phi.T @ g
            return (
                sign * (-pg * om**2) / alpha,
                np.zeros_like(om),
                sign * float(big - pg @ pf) / alpha,
            )

        out = {"shear": from_test(self.f, self.total_mass, 1.0)}
        g0, big0 = self._moment_vector(0.0)
        out["strain"] = from_test(g0, big0, -1.0)
        eps = self.params.gauge_spacing
        ge, bige = self._moment_vector(eps)
        se = from_test(ge, bige, -1.0)
        s0 = out["strain"]
        out["gauges"] = ((se[0] - s0[0]) / eps, (se[1] - s0[1]) / eps, (se[2] - s0[2]) / eps)
        out["tip"] = (phi.T @ self._field_row(self.params.length, 0), np.zeros(om.size), 0.0)
        self._pf = pf
        return out

    def closed_loop(self, gains: Gains) -> tuple[NDArray[Any], NDArray[Any], dict[str, Any]]:
        """Dense (A, B) of the closed loop with state [x, I, (v), eta, eta_t] (eta: the
        mesh's modal coordinates) and input [xd, xd_t, xd_tt], and the output rows. [SI]"""
        p = self.params
        c, k, k1, k2 = p.servo_gain, gains.k, gains.k1, gains.k2
        sens = self.sensors()
        key = (
            "strain" if p.controller == "strain" else ("shear" if p.sensor == "point" else "gauges")
        )
        a, b, gam = sens[key]
        om, _ = self.structural_modes()
        pf = self._pf
        n = om.size
        tau = p.motor_lag
        tau_eff = tau + c * k * gam
        has_v = not (p.ideal_servo and k * gam == 0)
        off = 3 if has_v else 2
        nz = off + 2 * n
        A = np.zeros((nz, nz))
        B = np.zeros((nz, 3))
        iw, iv = slice(off, off + n), slice(off + n, off + 2 * n)
        acc_z = np.zeros(nz)
        acc_u = np.zeros(3)
        if has_v:
            # (tau + c k gamma) x_tt = c (V0 - k s0) - [v for the velocity drive]
            acc_z[0] = -c * k1
            acc_z[1] = -c * k2
            acc_z[iw] = -c * k * a
            acc_z[iv] = -c * k * b
            acc_u[:] = [c * k1, 1.0, 0.0]  # c (xd_t / c + k1 xd)
            if p.motor == "velocity":
                acc_z[2] -= 1.0
            acc_z /= tau_eff
            acc_u /= tau_eff
            A[0, 2] = 1.0
            A[2] = acc_z
            B[2] = acc_u
        else:
            # ideal servo, no shear term: x_t = c V0, x_tt = c dV0/dt
            #   = xd_tt + (c^2 k1^2 - c k2) x + c^2 k1 k2 I + (c k2 - c^2 k1^2) xd
            A[0, 0], A[0, 1] = -c * k1, -c * k2
            B[0] = [c * k1, 1.0, 0.0]
            acc_z[0] = (c * k1) ** 2 - c * k2
            acc_z[1] = c * c * k1 * k2
            acc_u[:] = [c * k2 - (c * k1) ** 2, 0.0, 1.0]
        A[1, 0] = 1.0
        B[1, 0] = -1.0
        A[iw, iv] = np.eye(n)
        A[iv, iw] = -np.diag(om**2)
        A[iv, iv] = -np.diag(2 * p.damping_ratio * om)
        A[iv] -= np.outer(pf, acc_z)
        B[iv] -= np.outer(pf, acc_u)
        sig_z = np.zeros(nz)
        sig_z[iw], sig_z[iv] = a, b
        sig_z += gam * acc_z
        sig_u = gam * acc_u
        tip_row = np.zeros(nz)
        tip_row[iw] = sens["tip"][0]
        out = {
            "sensor": (sig_z, sig_u),
            "tip_deflection": tip_row,
            "has_v": has_v,
            "w": iw,
            "wt": iv,
            "acc": (acc_z, acc_u),
            "point_shear": sens["shear"],
            "tau_eff": tau_eff,
            "s0": (a, b),
        }
        return A, B, out

    def eigenvalues(self, gains: Gains) -> NDArray[Any]:
        """Closed-loop eigenvalues. [s^-1]"""
        A, _, _ = self.closed_loop(gains)
        return np.linalg.eigvals(A)

    def smooth_initial(self, tip_deflection: float = 0.01) -> NDArray[Any]:
        """A smooth, compatible initial deflection: the mesh's static response to the
        load q(r) = alpha w''''(r) of w(r) = 45 s^2 - 20 s^3 + s^6 (s = r / l), which is
        clamped, free (w''(l) = 0, w'''(l) = 0) and has w''''(0) = w'''''(0) = 0, so that with
        zero velocity it meets the root conditions (11) where the energy identity of
        Section II-B holds; being a discrete static solution, its discrete acceleration
        is the L2 projection of q, so E(0) converges under refinement. Scaled to the
        tip deflection. [m, rad]"""
        length = self.params.length
        xg, wg = np.polynomial.legendre.leggauss(6)
        h = self._h
        load = np.zeros(2 * (self.n_elements + 1))
        for e in range(self.n_elements):
            r = e * h + 0.5 * h * (xg + 1)
            xi = 0.5 * (xg + 1)
            q = self.params.alpha * 360.0 * (r / length) ** 2 / length**4
            n = _hermite(xi, h)
            load[2 * e : 2 * e + 4] += (n * (q * wg * 0.5 * h)).sum(axis=1)
        w = scipy.sparse.linalg.spsolve(self.K, load[self.free])
        return np.asarray(w * tip_deflection / w[-2])

    def simulate(
        self,
        gains: Gains,
        reference: Any,
        t_final: float,
        dt: float = 1e-3,
        w0: NDArray[Any] | None = None,
    ) -> FEMResponse:
        """Response to a reference (callable t -> (xd, xd_t, xd_tt)) from rest, or from
        the initial nodal deflection ``w0`` [m, rad], by exact first-order-hold stepping
        of the linear closed loop (no saturation)."""
        if not (np.isfinite(t_final) and t_final > 0):
            raise ValueError(f"t_final must be finite and > 0 [s], got {t_final!r}")
        if self.params.voltage_limit is not None:
            raise ValueError("FEMModel.simulate is linear: voltage_limit must be None [V]")
        p = self.params
        A, B, rows = self.closed_loop(gains)
        nz = A.shape[0]
        nt = int(round(t_final / dt)) + 1
        t = np.linspace(0.0, t_final, nt)
        xd, xd_t, xd_tt = reference(t)
        u = np.stack([xd, xd_t, xd_tt], axis=1)
        h = t[1] - t[0]
        big = np.zeros((nz + 6, nz + 6))
        big[:nz, :nz] = A * h
        big[:nz, nz : nz + 3] = B * h
        big[nz : nz + 3, nz + 3 :] = np.eye(3)
        e = scipy.linalg.expm(big)
        phi, g0, g1 = e[:nz, :nz], e[:nz, nz : nz + 3], e[:nz, nz + 3 :]
        z = np.zeros((nt, nz))
        if not rows["has_v"]:
            # ideal servo without shear term: the velocity step at t = 0+ kicks the arm
            c = p.servo_gain
            v0 = u[0, 1] / c + gains.k1 * u[0, 0]
            z[0, rows["wt"]] = -self._pf * c * v0
        if w0 is not None:
            w0 = np.asarray(w0, dtype=float)
            if w0.shape != (self.n_dof,) or not np.all(np.isfinite(w0)):
                raise ValueError(f"w0 must be {self.n_dof} finite nodal values [m, rad]")
            _, vecs = self.structural_modes()
            z[0, rows["w"]] = vecs.T @ (self.M @ w0)  # modal coordinates of w0
            if rows["has_v"] and p.ideal_servo:
                # compatible start: the cart already moves as the law says, x_t = c V(0)
                s0 = float(z[0, rows["w"]] @ rows["s0"][0])
                c = p.servo_gain
                z[0, 2] = c * (u[0, 1] / c - gains.k1 * (0.0 - u[0, 0]) - gains.k * s0)
        drive = u[:-1] @ g0.T + np.diff(u, axis=0) @ g1.T
        for i in range(nt - 1):
            z[i + 1] = phi @ z[i] + drive[i]
        zdot = z @ A.T + u @ B.T
        sig_z, sig_u = rows["sensor"]
        shear = z @ sig_z + u @ sig_u
        defl = z @ rows["tip_deflection"]
        acc = z @ rows["acc"][0] + u @ rows["acc"][1]
        # the voltage the law commands
        c = p.servo_gain
        k = gains.k
        volt = xd_t / c - gains.k1 * (z[:, 0] - xd) - gains.k2 * z[:, 1] - k * shear
        # energy (13) for y = w'': 1/2 int (w_t'')^2 + alpha/2 int (w'''')^2, with
        # alpha w'''' = -(w_tt + x_tt) from the PDE
        wt = z[:, rows["wt"]]
        wtt = zdot[:, rows["wt"]]
        om, _ = self.structural_modes()
        # int (w_t'')^2 = w_t.K w_t / alpha = sum omega^2 eta_t^2 / alpha; int w_tt^2 = sum eta_tt^2
        e_kin = 0.5 * (wt**2 @ om**2) / p.alpha
        field = np.sum(wtt**2, axis=1) + 2 * acc * (wtt @ self._pf) + acc**2 * self.total_mass
        energy = e_kin + field / (2 * p.alpha)
        # boundary rate x_tt * w_t'''(0); w_t'''(0) = d/dt of the point shear reading
        a_s, b_s, g_s = rows["point_shear"]
        shear_pt_dot = wt @ a_s + wtt @ b_s
        # the x_tt feedthrough's derivative, by differences of the smooth cart acceleration
        shear_pt_dot = shear_pt_dot + g_s * np.gradient(acc, t)
        return FEMResponse(
            t, z[:, 0], z[:, 0] + defl, defl, shear, volt, energy, acc * shear_pt_dot
        )


def fem_held_plant(fem: FEMModel) -> Any:
    """The FEM arm with the ideal velocity servo as a sampled-data plant
    (:class:`shearopt.sampled.HeldPlant`), in the mesh's modal coordinates: between
    samples the cart velocity is held (x_tt = 0, so the sensors read a . eta with no
    acceleration term); at a sample it jumps to c V and the arm gets the impulse
    eta_t -> eta_t - Phi^T f (c V - v). Lets :func:`shearopt.simulate.simulate`
    re-run a digital design on the independent discretization."""
    from .sampled import HeldPlant

    p = fem.params
    if not p.ideal_servo:
        raise ValueError(
            "fem_held_plant: only the ideal velocity servo (motor_lag = 0 [s]) is discretized"
        )
    sens = fem.sensors()
    om, _ = fem.structural_modes()
    pf = fem._pf
    n = om.size
    nz = 3 + 2 * n
    iw, iv = slice(3, 3 + n), slice(3 + n, 3 + 2 * n)
    F = np.zeros((nz, nz))
    F[0, 2] = 1.0
    F[iw, iv] = np.eye(n)
    F[iv, iw] = -np.diag(om**2)
    F[iv, iv] = -np.diag(2 * p.damping_ratio * om)
    H = np.zeros(nz)
    J = np.eye(nz)
    J[2, 2] = 0.0
    J[iv, 2] = pf
    Jv = np.zeros(nz)
    Jv[2] = p.servo_gain
    Jv[iv] = -pf * p.servo_gain
    key = "strain" if p.controller == "strain" else ("shear" if p.sensor == "point" else "gauges")
    Cy = np.zeros((3, nz))
    Cy[0, 0], Cy[1, 1] = 1.0, 1.0
    Cy[2, iw] = sens[key][0]
    cout = {}
    for name, k in (("deflection", "tip"), ("shear", key), ("root_strain", "strain")):
        r = np.zeros(nz)
        r[iw] = sens[k][0]
        cout[name] = r
    tip = cout["deflection"].copy()
    tip[0] = 1.0
    cout["tip"] = tip
    names = ("x", "I", "v", *[f"eta{i + 1}" for i in range(n)], *[f"deta{i + 1}" for i in range(n)])
    return HeldPlant(F, H, J, Jv, Cy, cout, names, p.servo_gain, True)
