"""International Roughness Index by the ASTM E1926 "golden car" quarter-car at 80 km/h.

The IRI (Sayers, Gillespie & Queiroz 1986, World Bank Technical Paper 45; Sayers 1995,
"On the calculation of International Roughness Index from longitudinal road profile",
Transportation Research Record 1501:1-12; ASTM E1926) is the accumulated suspension stroke
of a reference quarter-car driven over the profile at 80 km/h, divided by the distance, in
m/km. The golden car's parameters, normalised by the sprung mass::

    k1 = kt/ms = 653 s^-2,  k2 = ks/ms = 63.3 s^-2,  mu = mu/ms = 0.15,  c = cs/ms = 6.0 s^-1

    zs'' = -c (zs' - zu') - k2 (zs - zu)
    mu zu'' = c (zs' - zu') + k2 (zs - zu) - k1 (zu - y)
    IRI = 1000 / L * integral |zs' - zu'| dt           [m/km]

The standard's algorithm, as implemented here:

1. the profile is smoothed by a moving average of base length 250 mm (the tyre's
   enveloping, fixed by the standard) when the sample interval is shorter; on slopes, that
   is the slope over the base length ``(y[i+k] - y[i]) / (k dx)``, ``k = max(1,
   round(0.25 / dx))``;
2. the model is driven by the profile slope (so its states are the sprung and unsprung
   slopes and their rates, and a constant grade gives IRI 0), with the exact discrete
   transition for a slope held over each interval (``e^{A dt}``, ``dt = dx / V``);
3. the states start at the mean slope over the first 11 m (``(y(11 m) - y(0)) / 11``, rates
   zero), the standard's initialisation;
4. IRI is the mean of ``|z_s' - z_u'|`` over the samples, times 1000.

The recursion runs in the modal coordinates of the 4x4 system (four first-order complex
filters, scipy's ``lfilter``), which is exact and runs at C speed on profiles of any length.
"""

from __future__ import annotations

import math

import numpy as np

from mjroll.errors import InputError
from mjroll.road.roughness import CLASS_GD0_M3, TrackProfiles, iso8608_fit

#: ASTM E1926 golden-car parameters (per unit sprung mass) and reference speed.
K1_S2 = 653.0
K2_S2 = 63.3
MU = 0.15
C_S = 6.0
SPEED_MPS = 80.0 / 3.6
BASE_LENGTH_M = 0.25
INIT_LENGTH_M = 11.0
#: The widest sample interval [m]: its shortest resolved wave (2 m) must lie below the golden
#: car's sensitivity peak at 2.4 m (Sayers & Karamihas 1998, The Little Book of Profiling).
MAX_DX_M = 1.0


def golden_car_matrices():
    """State matrix ``A`` and input vector ``B`` of the golden car, states (zs, zs', zu, zu'),
    input the road height ``y`` (or, equivalently, slopes in and slopes out)."""
    A = np.array([[0.0, 1.0, 0.0, 0.0],
                  [-K2_S2, -C_S, K2_S2, C_S],
                  [0.0, 0.0, 0.0, 1.0],
                  [K2_S2 / MU, C_S / MU, -(K1_S2 + K2_S2) / MU, -C_S / MU]])
    B = np.array([0.0, 0.0, 0.0, K1_S2 / MU])
    return A, B


def golden_car_gain(wavelength_m):
    """Steady-state gain |(zs' - zu') / y'| of the golden car at 80 km/h for a sinusoidal
    profile of ``wavelength_m`` (no 250 mm pre-filter). The IRI of a sinusoid of amplitude
    ``a`` is ``1000 (2/pi) gain (2 pi a / lambda)`` times the pre-filter's ``sinc``."""
    lam = np.asarray(wavelength_m, dtype=float)
    s = 1j * 2.0 * np.pi * SPEED_MPS / lam
    # zs (s^2 + c s + k2) = (c s + k2) zu ;  zu (mu s^2 + c s + k2 + k1) - (c s + k2) zs = k1 y
    p = C_S * s + K2_S2
    d_s = s * s + p
    zu = K1_S2 / (MU * s * s + p + K1_S2 - p * p / d_s)
    zs = p * zu / d_s
    return np.abs(zs - zu)


def _smoothed_slopes(y: np.ndarray, dx_m: float) -> np.ndarray:
    k = max(1, int(round(BASE_LENGTH_M / dx_m)))
    if y.size <= k:
        return np.zeros(0)
    return (y[k:] - y[:-k]) / (k * dx_m)


def iri(profile_m, dx_m: float, *, speed_mps: float = SPEED_MPS) -> float:
    """International Roughness Index [m/km] of a profile ``profile_m`` [m] sampled every
    ``dx_m`` [m] (ASTM E1926; module docstring). The profile must be at least 11 m long
    (the initialisation length) plus one base length."""
    y = np.asarray(profile_m, dtype=float)
    if y.ndim != 1 or not np.all(np.isfinite(y)):
        raise InputError("the profile must be a finite 1-D array", source="profile")
    if not (math.isfinite(dx_m) and 0.0 < dx_m <= MAX_DX_M):
        raise InputError(f"sample interval must be in (0, {MAX_DX_M:g}] m, got {dx_m!r}",
                         source="dx_m")
    length = (y.size - 1) * dx_m
    if length < INIT_LENGTH_M + BASE_LENGTH_M:
        raise InputError(f"profile of {length:.2f} m is shorter than the "
                         f"{INIT_LENGTH_M:g} m the IRI needs", source="profile")
    slope = _smoothed_slopes(y, dx_m)
    i11 = int(round(INIT_LENGTH_M / dx_m))
    x0 = (y[i11] - y[0]) / INIT_LENGTH_M
    return float(1000.0 * np.mean(np.abs(_relative_slope(slope, dx_m, x0, speed_mps))))


def _relative_slope(slope: np.ndarray, dx_m: float, x0: float, speed_mps: float) -> np.ndarray:
    """Suspension relative slope zs' - zu' (per unit distance) at each sample after the
    first, driven by the held slopes, from states (x0, 0, x0, 0)."""
    from scipy.linalg import expm, solve
    from scipy.signal import lfilter

    A, B = golden_car_matrices()
    dt = dx_m / speed_mps
    F = expm(A * dt)
    G = solve(A, (F - np.eye(4)) @ B)          # A^-1 (e^{A dt} - I) B, slope held over dt
    lam, V = np.linalg.eig(F)
    Vi = np.linalg.inv(V)
    beta = Vi @ G
    q0 = Vi @ np.array([x0, 0.0, x0, 0.0])
    h = np.array([1.0, 0.0, -1.0, 0.0]) @ V
    out = np.zeros(slope.size)
    for j in range(4):
        # q[k+1] = lam q[k] + beta u[k]; the filter's output r[k] is q[k+1]
        r = lfilter([beta[j]], [1.0, -lam[j]], slope.astype(complex), zi=[lam[j] * q0[j]])[0]
        out += (h[j] * r).real
    return out


def iri_by_segment(profile_m, dx_m: float, segment_m: float = 100.0) -> np.ndarray:
    """IRI [m/km] of consecutive segments of ``segment_m`` (the usual reporting interval),
    each simulated over the whole profile so that the initialisation is that of the start;
    a last partial segment shorter than half ``segment_m`` is dropped."""
    y = np.asarray(profile_m, dtype=float)
    slope = _smoothed_slopes(y, dx_m)
    i11 = int(round(INIT_LENGTH_M / dx_m))
    if y.size <= i11:
        raise InputError("profile shorter than 11 m", source="profile")
    rel = np.abs(_relative_slope(slope, dx_m, (y[i11] - y[0]) / INIT_LENGTH_M, SPEED_MPS))
    per = max(1, int(round(segment_m / dx_m)))
    out = []
    for a in range(0, rel.size, per):
        seg = rel[a:a + per]
        if seg.size >= per / 2:
            out.append(1000.0 * float(np.mean(seg)))
    return np.array(out)


def iri_expected_iso8608(gd0_m3: float, band_cpm=(1e-4, 1e3), w: float = 2.0) -> float:
    """Expected IRI [m/km] of a Gaussian random profile with the ISO 8608 PSD (random
    vibration theory, independent of the time-domain simulation)::

        IRI = 1000 sqrt(2/pi) sqrt( integral |H(n)|^2 sinc^2(n b) (2 pi n)^2 Gd(n) dn )

    with ``H`` :func:`golden_car_gain` and ``sinc`` the 250 mm pre-filter. For ``w = 2`` the
    slope PSD is white and the IRI grows with ``sqrt(Gd(n0))``."""
    from scipy.integrate import quad

    def integrand(n):
        x = math.pi * n * BASE_LENGTH_M
        ma = math.sin(x) / x
        g = float(golden_car_gain(1.0 / n))
        return g * g * ma * ma * (2 * math.pi * n) ** 2 * gd0_m3 * (n / 0.1) ** (-w)

    lo, hi = band_cpm
    pts = [p for p in (0.01, 0.1, 1.0, 10.0, 100.0) if lo < p < hi]
    edges = [lo, *pts, hi]
    total = sum(quad(integrand, a, b, limit=400)[0] for a, b in zip(edges[:-1], edges[1:]))
    return 1000.0 * math.sqrt(2.0 / math.pi) * math.sqrt(total)


def iso8608_iri_table() -> list[dict]:
    """Expected IRI [m/km] at the lower limit, geometric mean and upper limit of each ISO 8608
    class A-E (:func:`iri_expected_iso8608`). ``python -m mjroll.road.iri`` prints it."""
    rows = []
    for c in "ABCDE":
        g = CLASS_GD0_M3[c]
        rows.append({"class": c, "iri_low": 0.0 if c == "A" else iri_expected_iso8608(g / 2),
                     "iri_mean": iri_expected_iso8608(g), "iri_high": iri_expected_iso8608(2 * g)})
    return rows


def surface_report(profiles: TrackProfiles, track_m: float = 1.6) -> list[dict]:
    """IRI and ISO 8608 fit of the wheel tracks of a surface: the tracks at ``-B/2`` and
    ``+B/2`` (interpolated for a grid). Where the IRI cannot be computed, ``iri_m_per_km``
    is None and ``iri_note`` says why (a profile shorter than the IRI's 11 m start, samples
    wider apart than :data:`MAX_DX_M`)."""
    out = []
    for label, v in (("right", -track_m / 2.0), ("left", track_m / 2.0)):
        z = profiles.track(v)
        row = {"track": label, "v_m": v}
        length = (z.size - 1) * profiles.ds_m
        row["iri_m_per_km"] = None
        if profiles.ds_m > MAX_DX_M:
            row["iri_note"] = (f"not available: samples {profiles.ds_m:g} m apart, the IRI "
                               f"needs at most {MAX_DX_M:g} m")
        elif length <= INIT_LENGTH_M + 1.0:
            row["iri_note"] = (f"not available: the profile is {length:.1f} m long, the IRI "
                               f"needs more than {INIT_LENGTH_M + 1.0:g} m")
        else:
            row["iri_m_per_km"] = iri(z, profiles.ds_m)
        try:
            fit = iso8608_fit(z, profiles.ds_m)
            row.update({"gd0_m3": fit["gd0_m3"], "iso8608_class": fit["road_class"],
                        "w_free": fit["w_free"]})
        except InputError:
            row.update({"gd0_m3": None, "iso8608_class": None, "w_free": None})
        row["rms_mm"] = float(np.std(z) * 1000.0)
        out.append(row)
    return out


if __name__ == "__main__":  # pragma: no cover
    print("ISO 8608 class   IRI at lower limit   geometric mean   upper limit  [m/km]")
    for r in iso8608_iri_table():
        print(f"{r['class']:>9}        {r['iri_low']:10.2f}       {r['iri_mean']:10.2f}    "
              f"{r['iri_high']:10.2f}")


#: The IRI a surface may be scaled to [m/km]: from a new motorway's (about 0.5) to a rough
#: unpaved road's (the IRI's own scale, Sayers, Gillespie & Queiroz 1986, World Bank
#: Technical Paper 45, runs to about 20 m/km for rough unpaved roads).
IRI_LIMITS_M_PER_KM = (0.1, 20.0)


def scaled_to_iri(profiles, iri_m_per_km: float, track_m: float = 1.6):
    """``profiles`` (a :class:`~mjroll.road.roughness.TrackProfiles`) with every height scaled
    so that the mean IRI of its two wheel tracks (:func:`surface_report`) is ``iri_m_per_km``.

    The IRI is linear in the profile's amplitude (the golden car is a linear filter of the
    profile and the IRI the mean of its rectified output, Sayers 1995), so the scaled surface
    keeps the shape of its spectrum and coherence and has exactly the IRI asked for.
    """
    from dataclasses import replace

    lo, hi = IRI_LIMITS_M_PER_KM
    if not (isinstance(iri_m_per_km, (int, float)) and math.isfinite(iri_m_per_km)
            and lo <= iri_m_per_km <= hi):
        raise InputError(f"{iri_m_per_km!r} m/km is outside {lo:g}..{hi:g} m/km",
                         source="--iri")
    now = [r["iri_m_per_km"] for r in surface_report(profiles, track_m)]
    if any(v is None for v in now) or not np.mean(now) > 0.0:
        raise InputError("the surface is too short or too smooth to scale to an IRI "
                         "(at least 12 m of roughness)", source="--iri")
    k = float(iri_m_per_km) / float(np.mean(now))
    return replace(profiles, z_m=np.asarray(profiles.z_m) * k,
                   source=f"{profiles.source}, scaled to IRI {iri_m_per_km:g} m/km")

