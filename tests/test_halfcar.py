"""Half-car (Eqs. 1-5) against closed forms: static loads, steady transfer, frequencies."""

import math
from dataclasses import replace

import numpy as np
import pytest

from mjroll.cycles import load_cycle
from mjroll.halfcar import (axle_loads_N, discretise, expm, natural_frequencies_hz,
                            simulate_states, state_space, static_deflection, trapezoid)
from mjroll.vehicle import GRAVITY_MPS2, default_vehicle

V = default_vehicle()
L = V.lf_m + V.lr_m


def test_expm_closed_forms():
    w, t = 2.3, 1.7
    rot = expm(np.array([[0.0, -w], [w, 0.0]]) * t)
    assert np.allclose(rot, [[math.cos(w * t), -math.sin(w * t)],
                             [math.sin(w * t), math.cos(w * t)]], atol=1e-13)
    # nilpotent: exp(N) = I + N + N^2/2
    N = np.array([[0.0, 2.0, 3.0], [0.0, 0.0, 5.0], [0.0, 0.0, 0.0]])
    assert np.allclose(expm(N), np.eye(3) + N + N @ N / 2, atol=1e-13)
    # the half-car matrix over 1 s, against its eigen-decomposition
    A, _ = state_space(V)
    lam, vec = np.linalg.eig(A)
    ref = (vec @ np.diag(np.exp(lam)) @ np.linalg.inv(vec)).real
    assert np.allclose(expm(A), ref, rtol=1e-11, atol=1e-12)


def test_static_axle_loads_at_rest():
    t, x, a = simulate_states(np.array([0.0, 10.0]), np.zeros(2), V, 10.0)
    ff, fr = axle_loads_N(x, V)
    assert np.all(a == 0) and np.allclose(x, 0.0)
    assert round(ff[0]) == 10085 and round(fr[0]) == 8907
    assert ff[0] == pytest.approx(V.mass_kg * GRAVITY_MPS2 * V.lr_m / L, rel=1e-12)
    # the equilibrium sits below the unloaded position by the springs' static deflection
    z_s, th_s = static_deflection(V)
    assert -2 * V.front.stiffness_N_per_m * (z_s - V.lf_m * th_s) == pytest.approx(ff[0])
    assert -2 * V.rear.stiffness_N_per_m * (z_s + V.lr_m * th_s) == pytest.approx(fr[0])


@pytest.mark.parametrize("accel", [1.0, -1.5, 3.8])
def test_steady_load_transfer(accel):
    t_k = np.array([0.0, 40.0])
    t, x, _ = simulate_states(t_k, np.array([10.0, 10.0 + accel * 40.0]), V, 10.0)
    ff, fr = axle_loads_N(x, V)
    dF = V.mass_kg * accel * V.cg_height_m / L  # 353 N per m/s^2
    f0, r0 = V.static_axle_loads_N()
    # after the transients (slowest time constant ~0.2 s) the transfer is m a h / L
    assert fr[-1] - r0 == pytest.approx(dF, rel=1e-9)
    assert ff[-1] - f0 == pytest.approx(-dF, rel=1e-9)
    # accelerating squats: nose up is negative pitch (ISO 8855, nose-down positive)
    assert np.sign(x[-1, 1]) == -np.sign(accel)


def _closed_form_frequencies(v):
    kf, kr = 2 * v.front.stiffness_N_per_m, 2 * v.rear.stiffness_N_per_m
    lf, lr, m, iyy = v.lf_m, v.lr_m, v.mass_kg, v.iyy_kgm2
    k11, k12, k22 = kf + kr, kr * lr - kf * lf, kf * lf**2 + kr * lr**2
    # det(K - w^2 M) = 0: m I w^4 - (m k22 + I k11) w^2 + (k11 k22 - k12^2) = 0
    p, q = m * iyy, -(m * k22 + iyy * k11)
    r = k11 * k22 - k12**2
    disc = math.sqrt(q * q - 4 * p * r)
    w2 = sorted([(-q - disc) / (2 * p), (-q + disc) / (2 * p)])
    return [math.sqrt(w) / (2 * math.pi) for w in w2]


def test_undamped_natural_frequencies():
    f1, f2 = natural_frequencies_hz(V)
    c1, c2 = _closed_form_frequencies(V)
    assert f1 == pytest.approx(c1, rel=1e-10) and f2 == pytest.approx(c2, rel=1e-10)
    assert 0.8 < f1 < 1.0 and 1.2 < f2 < 1.4  # 0.91 and 1.27 Hz for the paper's SUV
    # the exact discretisation returns a pure mode to its start after one period
    und = replace(V, front=replace(V.front, damping_Ns_per_m=0.0),
                  rear=replace(V.rear, damping_Ns_per_m=0.0))
    A, b = state_space(und)
    lam, vec = np.linalg.eig(A)
    k = int(np.argmin(np.abs(lam.imag - 2 * math.pi * f1)))
    x0 = vec[:, k].real / np.abs(vec[:, k].real).max() * 0.01
    # a real mode shape needs both members of the conjugate pair: x0 from Re(v e^{iwt})
    phi, _ = discretise(A, b, 1.0 / f1)
    assert np.allclose(phi @ x0, x0, atol=1e-12)
    phi_half, _ = discretise(A, b, 0.5 / f1)
    assert np.allclose(phi_half @ x0, -x0, atol=1e-12)


def test_discretisation_matches_fine_rk4():
    cyc = load_cycle("nedc").segment(10.0, 40.0)
    t, x, _ = simulate_states(cyc.time_s, cyc.speed_mps, V, 10.0)
    A, b = state_space(V)
    h = 1e-3
    y = np.zeros(4)
    ref = [y.copy()]
    for i in range(int(round(cyc.duration_s / h))):
        tm = i * h
        a = float(cyc.accel_at(tm + 0.5 * h))  # piecewise constant, h divides 1 s

        def f(s, a=a):
            return A @ s + b * a

        k1 = f(y)
        k2 = f(y + 0.5 * h * k1)
        k3 = f(y + 0.5 * h * k2)
        k4 = f(y + h * k3)
        y = y + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        if (i + 1) % 100 == 0:
            ref.append(y.copy())
    ref = np.array(ref)
    assert ref.shape == x.shape
    assert np.max(np.abs(ref - x)) < 1e-10 * max(1.0, np.abs(x).max()) + 1e-12
    assert np.abs(x[:, 1]).max() > 1e-3  # something happened (pitch of a few mrad)


@pytest.mark.parametrize("name", ["nedc", "ftp75", "hwfet"])
def test_mean_axle_loads_equal_static(name):
    cyc = load_cycle(name)
    t, x, _ = simulate_states(cyc.time_s, cyc.speed_mps, V, 10.0)
    ff, fr = axle_loads_N(x, V)
    f0, r0 = V.static_axle_loads_N()
    T = t[-1] - t[0]
    assert np.ptp(ff) > 300  # the loads do move
    # d(momentum)/dt and d(angular momentum)/dt average to ~0 over a cycle from rest to rest
    assert trapezoid(ff, t) / T == pytest.approx(f0, abs=0.05)
    assert trapezoid(fr, t) / T == pytest.approx(r0, abs=0.05)


def test_non_uniform_trace_grid():
    # a user trace with uneven sample spacing: grid contains its samples, results are exact
    t_k = np.array([0.0, 0.35, 1.0, 2.5, 4.0])
    v_k = np.array([0.0, 0.5, 1.2, 3.0, 3.0])
    t, x, a = simulate_states(t_k, v_k, V, 10.0)
    assert set(np.round(t_k, 12)) <= set(np.round(t, 12))
    assert np.all(np.diff(t) > 0) and np.max(np.diff(t)) <= 0.1 + 1e-12
    A, b = state_space(V)
    y = np.zeros(4)
    for k in range(4):
        phi, g = discretise(A, b, t_k[k + 1] - t_k[k])
        y = phi @ y + g * (v_k[k + 1] - v_k[k]) / (t_k[k + 1] - t_k[k])
    assert np.allclose(x[-1], y, atol=1e-14)
    assert a[np.searchsorted(t, 1.0)] == pytest.approx(1.8 / 1.5)
