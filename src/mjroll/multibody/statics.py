"""Statics of the body-fixed SUV on four pads: the equilibrium solver that the K&C rig
(:class:`mjroll.multibody.kc.StaticRig`) and the MJCF generator's wheel-rate correction
(:func:`mjroll.multibody.model.generate`) share.

:class:`PadRig` takes a compiled fixed-body model and finds each load case's exact static
equilibrium of the model's own forces by Newton's method (the equations and the load
cases: :mod:`mjroll.multibody.kc`); :func:`bounce_wheel_rates_Npm` is the rig's bounce
test reduced to the wheel rate per axle. Nothing here loads a model, so the generator can
measure the text it is building before any model of it can be loaded.
"""

from __future__ import annotations

import mujoco
import numpy as np

from mjroll.errors import SimulationError
from mjroll.multibody import hardpoints as hp
from mjroll.multibody.steering import set_rack_position


def equality_rows(model, data) -> tuple[np.ndarray, np.ndarray]:
    """(J, r): the equality-constraint Jacobian rows and residuals of the current pose."""
    rows = np.flatnonzero(data.efc_type == mujoco.mjtConstraint.mjCNSTR_EQUALITY)
    if mujoco.mj_isSparse(model):
        jac = np.zeros((data.nefc, model.nv))
        mujoco.mju_sparse2dense(jac, data.efc_J, data.efc_J_rownnz, data.efc_J_rowadr,
                                data.efc_J_colind)
    else:
        jac = np.asarray(data.efc_J).reshape(data.nefc, model.nv)
    return jac[rows].copy(), np.asarray(data.efc_pos)[rows].copy()


class PadRig:
    """The body-fixed SUV (a compiled fixed-body ``model`` and its ``info``) on four pads;
    :meth:`solve` finds a load case's equilibrium (see the module docstring)."""

    def __init__(self, model, info, suspension: str = "compliant"):
        self.model, self.info = model, info
        m, info = self.model, self.info
        self.suspension = suspension
        self.data = mujoco.MjData(m)
        mujoco.mj_forward(m, self.data)
        d = self.data
        spin = {info.spin_dof_adr[c] for c in hp.CORNERS}
        self.free = np.array([k for k in range(m.nv) if k not in spin])
        self.qpos0 = d.qpos.copy()
        # each wheel's design contact point, as a point of the wheel body
        self.cp_local = {}
        for c in hp.CORNERS:
            b = info.wheel_body[c]
            p = d.site_xpos[info.wheel_centre_site[c]] - [0.0, 0.0,
                                                           hp.ride_height_wheel_centre_m(c)]
            rot = d.xmat[b].reshape(3, 3)
            self.cp_local[c] = rot.T @ (p - d.xpos[b])
        self.z0 = {c: float(self.contact_point(c)[2]) for c in hp.CORNERS}
        self._jp = np.zeros((3, m.nv))
        self._jr = np.zeros((3, m.nv))
        self.lam = None
        self.f_pad = None

    # -- geometry -----------------------------------------------------------------------
    def contact_point(self, corner: str) -> np.ndarray:
        d, b = self.data, self.info.wheel_body[corner]
        return d.xpos[b] + d.xmat[b].reshape(3, 3) @ self.cp_local[corner]

    def wheel_centre(self, corner: str) -> np.ndarray:
        return self.data.site_xpos[self.info.wheel_centre_site[corner]].copy()

    # -- the residual ---------------------------------------------------------------------
    def _generalised_load(self, loads: dict) -> np.ndarray:
        """Generalised force of the rig's loads: ``{corner: {"force": (3,), "at": "contact"
        | "centre", "moment": (3,)}}`` (world frame)."""
        m, d = self.model, self.data
        q = np.zeros(m.nv)
        for c, ld in loads.items():
            b = self.info.wheel_body[c]
            point = self.contact_point(c) if ld.get("at", "contact") == "contact" \
                else self.wheel_centre(c)
            mujoco.mj_jac(m, d, self._jp, self._jr, point, b)
            q += self._jp.T @ np.asarray(ld.get("force", (0.0, 0.0, 0.0)), float)
            q += self._jr.T @ np.asarray(ld.get("moment", (0.0, 0.0, 0.0)), float)
        return q

    def _residual(self, lam, f_pad, loads, targets):
        m, d = self.model, self.data
        mujoco.mj_forward(m, d)
        jeq, req = equality_rows(m, d)
        jz = []
        rz = []
        for c in hp.CORNERS:
            mujoco.mj_jac(m, d, self._jp, None, self.contact_point(c),
                          self.info.wheel_body[c])
            jz.append(self._jp[2].copy())
            rz.append(self.contact_point(c)[2] - targets[c])
        jz = np.array(jz)
        force = (d.qfrc_passive - d.qfrc_bias + jeq.T @ lam + jz.T @ f_pad
                 + self._generalised_load(loads))
        return force[self.free], req, np.array(rz), jeq, jz

    def solve(self, loads: dict | None = None, pad_dz_m: dict | None = None,
              rack_m: float = 0.0, tol_N: float = 1e-7, max_iter: int = 30) -> None:
        """Equilibrium of one load case, by continuation from the current state: ``loads``
        as :meth:`_generalised_load`, pads raised by ``pad_dz_m[corner]`` [m], the held
        steering wheel (the rack spring's reference, or the rigid rack's position) moved
        by ``rack_m``."""
        m, d = self.model, self.data
        loads = loads or {}
        targets = {c: self.z0[c] + (pad_dz_m or {}).get(c, 0.0) for c in hp.CORNERS}
        set_rack_position(m, self.info, rack_m)
        n = len(self.free)
        mujoco.mj_forward(m, d)
        n_eq = equality_rows(m, d)[1].size
        if self.lam is None or self.lam.size != n_eq:
            self.lam = np.zeros(n_eq)
            self.f_pad = np.array([hp.static_wheel_load_N(c) for c in hp.CORNERS])
        h = 1e-7
        for _ in range(max_iter):
            rf, req, rz, jeq, jz = self._residual(self.lam, self.f_pad, loads, targets)
            scale = max(1.0, float(np.max(np.abs(self.f_pad))))
            if (np.max(np.abs(rf)) < tol_N * scale and np.max(np.abs(req)) < 1e-12
                    and np.max(np.abs(rz)) < 1e-12):
                return
            # tangent of the force residual by central differences in the free dofs
            kt = np.empty((n, n))
            q0 = d.qpos.copy()
            for j, k in enumerate(self.free):
                dq = np.zeros(m.nv)
                dq[k] = h
                mujoco.mj_integratePos(m, d.qpos, dq, 1.0)
                fp = self._residual(self.lam, self.f_pad, loads, targets)[0]
                d.qpos[:] = q0
                dq[k] = -h
                mujoco.mj_integratePos(m, d.qpos, dq, 1.0)
                fm = self._residual(self.lam, self.f_pad, loads, targets)[0]
                d.qpos[:] = q0
                kt[:, j] = (fp - fm) / (2 * h)
            self._residual(self.lam, self.f_pad, loads, targets)
            a = jeq[:, self.free]
            b = jz[:, self.free]
            ne, nz = a.shape[0], b.shape[0]
            big = np.zeros((n + ne + nz, n + ne + nz))
            big[:n, :n] = kt
            big[:n, n:n + ne] = a.T
            big[:n, n + ne:] = b.T
            big[n:n + ne, :n] = a
            big[n + ne:, :n] = b
            rhs = -np.concatenate([rf, req, rz])
            sol = np.linalg.lstsq(big, rhs, rcond=None)[0]
            dq = np.zeros(m.nv)
            dq[self.free] = sol[:n]
            mujoco.mj_integratePos(m, d.qpos, dq, 1.0)
            self.lam = self.lam + sol[n:n + ne]
            self.f_pad = self.f_pad + sol[n + ne:]
        rf, req, rz, _, _ = self._residual(self.lam, self.f_pad, loads, targets)
        raise SimulationError(f"the static equilibrium did not converge in {max_iter} Newton "
                              f"steps (force residual {np.max(np.abs(rf)):.3g} N, loop "
                              f"closure {np.max(np.abs(req)):.3g} m)")

    def reset(self) -> None:
        self.data.qpos[:] = self.qpos0
        self.lam = None
        set_rack_position(self.model, self.info, 0.0)
        mujoco.mj_forward(self.model, self.data)


def bounce_wheel_rates_Npm(rig: PadRig, step_m: float = 0.005) -> dict:
    """Suspension wheel rate per axle [N/m] at ride height: the pads' force change over a
    parallel travel of +-``step_m`` (the rig's bounce test; with the compliant suspension
    the bushings and links deflect under the changing loads)."""
    rig.reset()
    pads = []
    for z in (-step_m, 0.0, step_m):
        rig.solve(pad_dz_m={c: z for c in hp.CORNERS})
        pads.append({c: float(f) for c, f in zip(hp.CORNERS, rig.f_pad)})
    rig.reset()
    return {axle: float(np.mean([(pads[2][c] - pads[0][c]) / (2 * step_m) for c in cs]))
            for axle, cs in (("front", hp.FRONT_CORNERS), ("rear", hp.REAR_CORNERS))}
