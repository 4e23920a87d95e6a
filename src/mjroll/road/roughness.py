"""Road roughness: ISO 8608 random profiles for two wheel tracks, their PSD, and the tyre's
enveloping of short wavelengths.

ISO 8608 (Mechanical vibration - Road surface profiles - Reporting of measured data,
1995/2016) describes a road's vertical displacement by its one-sided power spectral density
over spatial frequency ``n`` [cycles/m]::

    Gd(n) = Gd(n0) * (n / n0) ** -w,        n0 = 0.1 cycles/m,  w = 2

and classifies roads A-H by ``Gd(n0)``: the class geometric means are 16, 64, 256, 1024,
4096, 16384, 65536, 262144 x 1e-6 m^3 (each class a factor 4, its limits at the geometric
means of neighbouring classes: A < 32, B 32-128, C 128-512, ...). The standard's band is
0.011 <= n <= 2.83 cycles/m (wavelengths 91 m to 0.35 m); mjroll generates by default up to
10 cycles/m (0.1 m) because the tyre's enveloping of short wavelengths is the point of
modelling the contact, and says so: above 2.83 cycles/m the PSD law is an extrapolation.

Generation (:func:`iso8608_profiles`): the sum of sinusoids on the FFT grid of the record
(ISO 8608 Annex-style harmonic superposition, Cebon 1999 Ch. 2), with deterministic
amplitudes ``A_k = sqrt(2 Gd(n_k) dn)`` and random phases from a seeded numpy ``Generator``,
evaluated with one inverse real FFT. Deterministic amplitudes make the record's periodogram
equal to the target PSD at every frequency line (no chi-square scatter), so a record of any
length has its class exactly; the random phases make it a Gaussian-looking profile.

Left and right tracks (:func:`isotropic_coherence`): for a homogeneous isotropic surface
(Kamash & Robson 1978, J. Sound Vib. 57:89-100; discussed by Bogsjo 2008, VSD 46 S1:189-199)
the cross spectrum of two parallel tracks a distance ``B`` apart follows from the 2-D
spectrum. With ``w = 2`` the 2-D spectrum is ``Phi(k) = Gd(n0) n0^2 / 2 * k^-3`` and the
integral has a closed form: the ratio of cross to auto spectrum is::

    rho(n) = u K1(u),     u = 2 pi n B

(``K1`` the modified Bessel function of the second kind; ``rho -> 1`` for long waves,
``rho ~ sqrt(pi u / 2) exp(-u)`` for short ones; the coherence is ``rho^2``). The right
track's sinusoid at each frequency line is the left's shifted in phase by ``+-acos(rho)``
(random sign): both tracks keep the deterministic class amplitudes, and the cross spectrum
averaged over neighbouring lines is ``rho`` times the PSD, real, as the isotropic model has
it.

Enveloping (:func:`envelope_tandem_cam`, :func:`envelope_moving_average`): a tyre does not
follow the road at a point: over its contact length it bridges short dips and rides over
sharp edges. mjroll uses the tandem elliptical cam of Schmeitz & Pacejka (Schmeitz,
Besselink & Jansen, "A semi-empirical three-dimensional model of the pneumatic tyre rolling
over arbitrarily uneven road surfaces", VSD 41 suppl., 2004; the same model is in MF-Swift):
an elliptical cam (super-ellipse of semi-axes ``a_e``, ``b_e`` and order ``c_e``) is lowered
onto the road at the front and at the rear of the contact, ``l_s`` apart; the effective road
height is the mean of the two cams' bottom heights and the effective slope their difference
over ``l_s``. The moving average over the contact length (a footprint that follows the road
rigidly) shares the signature; it bridges dips but cannot ride over edges, and is the simpler
reference. Both are computed once per run for the whole profile.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from mjroll.errors import InputError

N0_CPM = 0.1            # ISO 8608 reference spatial frequency [cycles/m]
WAVINESS = 2.0          # ISO 8608 exponent w of the fitted PSD
BAND_ISO_CPM = (0.011, 2.83)   # ISO 8608 band for classification [cycles/m]
BAND_DEFAULT_CPM = (0.011, 10.0)  # generated band: ISO low end, 0.1 m short wavelength
DX_DEFAULT_M = 0.05     # sample spacing of generated profiles (Nyquist 10 cycles/m)

#: Largest seed of a surface (numpy's SeedSequence takes any non-negative integer; this keeps
#: it a signed 64-bit number in files and JSON).
MAX_SEED = 2**63 - 1
#: The most heights a surface may hold (rows x tracks): 50 km of two tracks at 0.05 m, more
#: than any regulated cycle covers (WLTC 23 km). The route, its surface and a run's road
#: tables take about 10 MB per km of such a surface (202 MB for 20 km of class C,
#: benchmarks/bench_road_memory.py), so this is about 0.5 GB.
MAX_SURFACE_VALUES = 2_000_000

#: ISO 8608 class geometric means Gd(n0) [m^3] (16e-6 m^3 for class A, x4 per class).
CLASS_GD0_M3 = {c: 16e-6 * 4.0 ** i for i, c in enumerate("ABCDEFGH")}


def class_limits_m3(road_class: str) -> tuple[float, float]:
    """Lower and upper ISO 8608 limits of Gd(n0) [m^3] of ``road_class`` (A has 0 below)."""
    g = CLASS_GD0_M3[_class_key(road_class)]
    lo = 0.0 if road_class.upper() == "A" else g / 2.0
    return lo, g * 2.0


def _class_key(road_class: str) -> str:
    key = str(road_class).strip().upper()
    if key not in CLASS_GD0_M3:
        raise InputError(f"unknown ISO 8608 class {road_class!r} (A-H)", source="road class")
    return key


def classify_gd0(gd0_m3: float) -> str:
    """ISO 8608 class letter of a fitted ``Gd(n0)`` [m^3]."""
    for c, g in CLASS_GD0_M3.items():
        if gd0_m3 < 2.0 * g:
            return c
    return "H"


def iso8608_psd(n_cpm, gd0_m3: float, w: float = WAVINESS):
    """ISO 8608 displacement PSD ``Gd(n) = Gd(n0) (n/n0)^-w`` [m^3] at ``n_cpm`` [cycles/m]."""
    n = np.asarray(n_cpm, dtype=float)
    return gd0_m3 * (n / N0_CPM) ** (-w)


def isotropic_coherence(n_cpm, separation_m: float):
    """Ratio ``rho(n) = u K1(u)``, ``u = 2 pi n B``, of cross to auto PSD of two parallel tracks
    ``separation_m`` apart on an isotropic surface with ``w = 2`` (Kamash & Robson 1978).

    The (squared) coherence is ``rho**2``. ``rho(0) = 1``.
    """
    from scipy.special import k1

    u = 2.0 * np.pi * np.asarray(n_cpm, dtype=float) * float(separation_m)
    with np.errstate(invalid="ignore", divide="ignore"):
        r = np.where(u > 0.0, u * k1(np.where(u > 0.0, u, 1.0)), 1.0)
    return np.where(u > 700.0, 0.0, r)


@dataclass(frozen=True, eq=False)
class TrackProfiles:
    """Road roughness along one or more parallel tracks: heights ``z_m[i, k]`` [m] at distance
    ``s0_m + i ds_m`` and lateral offset ``v_m[k]`` (left positive, increasing), with the
    description of where they came from. Used as a route's surface."""

    s0_m: float
    ds_m: float
    v_m: np.ndarray
    z_m: np.ndarray
    name: str = ""
    source: str = ""

    def __post_init__(self):
        v = np.atleast_1d(np.asarray(self.v_m, dtype=float))
        z = np.asarray(self.z_m, dtype=float)
        if z.ndim == 1:
            z = z[:, None]
        if z.ndim != 2 or z.shape[1] != v.size or z.shape[0] < 2:
            raise ValueError("track profiles need z_m of shape (n >= 2, len(v_m))")
        if v.size > 1 and np.any(np.diff(v) <= 0.0):
            raise ValueError("track offsets v_m must increase")
        if not (np.all(np.isfinite(z)) and np.all(np.isfinite(v))):
            raise ValueError("track profiles must be finite")
        if not (self.ds_m > 0.0 and math.isfinite(self.s0_m)):
            raise ValueError("track profiles need ds_m > 0 and a finite s0_m")
        z.setflags(write=False)
        v.setflags(write=False)
        object.__setattr__(self, "v_m", v)
        object.__setattr__(self, "z_m", z)

    @property
    def n(self) -> int:
        return self.z_m.shape[0]

    @property
    def s_m(self) -> np.ndarray:
        return self.s0_m + self.ds_m * np.arange(self.n)

    @property
    def end_m(self) -> float:
        return self.s0_m + self.ds_m * (self.n - 1)

    def track(self, v_m: float) -> np.ndarray:
        """The profile at lateral offset ``v_m``: linear between tracks, the border track
        beyond them (OpenCRG's default border mode, "keep last")."""
        v = self.v_m
        if v.size == 1:
            return self.z_m[:, 0].copy()
        k = int(np.clip(np.searchsorted(v, v_m) - 1, 0, v.size - 2))
        f = float(np.clip((v_m - v[k]) / (v[k + 1] - v[k]), 0.0, 1.0))
        return (1.0 - f) * self.z_m[:, k] + f * self.z_m[:, k + 1]

    def height_at(self, s_m, v_m):
        """Bilinear height [m] at route distance(s) ``s_m`` and lateral offset(s) ``v_m``
        (held at the borders), vectorised."""
        s = np.asarray(s_m, dtype=float)
        v = np.asarray(v_m, dtype=float)
        s, v = np.broadcast_arrays(s, v)
        fi = np.clip((s - self.s0_m) / self.ds_m, 0.0, self.n - 1.0)
        i = np.minimum(fi.astype(int), self.n - 2)
        fs = fi - i
        if self.v_m.size == 1:
            col = self.z_m[:, 0]
            out = (1.0 - fs) * col[i] + fs * col[i + 1]
        else:
            vv = self.v_m
            k = np.clip(np.searchsorted(vv, v) - 1, 0, vv.size - 2)
            fv = np.clip((v - vv[k]) / (vv[k + 1] - vv[k]), 0.0, 1.0)
            z = self.z_m
            out = ((1.0 - fs) * ((1.0 - fv) * z[i, k] + fv * z[i, k + 1])
                   + fs * ((1.0 - fv) * z[i + 1, k] + fv * z[i + 1, k + 1]))
        return float(out) if out.ndim == 0 else out


# --- generation ------------------------------------------------------------------------------
def iso8608_profiles(road_class: str | float, length_m: float, *, seed: int = 1,
                     track_m: float = 1.6, dx_m: float = DX_DEFAULT_M,
                     band_cpm: tuple[float, float] = BAND_DEFAULT_CPM, s0_m: float = 0.0,
                     coherence: str = "isotropic") -> TrackProfiles:
    """Random left/right road profiles of an ISO 8608 class (sum of sinusoids, seeded).

    Parameters
    ----------
    road_class : class letter A-H (its geometric mean Gd(n0)) or Gd(n0) itself [m^3].
    length_m : profile length [m] (the record holds ``ceil(length / dx) + 1`` samples).
    seed : seed of numpy's default ``Generator`` (PCG64) for the phases.
    track_m : lateral distance B between the two tracks [m]; tracks at ``v = -B/2`` (right)
        and ``+B/2`` (left).
    dx_m : sample spacing [m]; the band is cut at the Nyquist frequency ``1/(2 dx)``.
    band_cpm : (n_min, n_max) [cycles/m] of the generated spectrum; zero outside.
    s0_m : route distance of the first sample [m].
    coherence : ``"isotropic"`` (rho = u K1(u), module docstring), ``"independent"`` (no
        correlation) or ``"identical"`` (both tracks the same: no roll input).

    Returns :class:`TrackProfiles` with ``v_m = (-B/2, +B/2)``, mean zero.
    """
    if isinstance(road_class, str):
        key = _class_key(road_class)
        gd0 = CLASS_GD0_M3[key]
        label = f"ISO 8608 class {key}"
    else:
        gd0 = float(road_class)
        label = f"ISO 8608 Gd(n0) = {gd0 * 1e6:g}e-6 m^3"
    if not (math.isfinite(gd0) and gd0 > 0.0):
        raise InputError(f"Gd(n0) must be positive, got {road_class!r}", source="road class")
    if not (math.isfinite(length_m) and length_m > 0.0):
        raise InputError(f"must be a positive length, got {length_m!r}", source="length_m")
    if not (math.isfinite(dx_m) and 0.0 < dx_m <= 0.5):
        raise InputError(f"must be within (0, 0.5] m, got {dx_m!r}", source="dx_m")
    if not (math.isfinite(track_m) and track_m > 0.0):
        raise InputError(f"must be positive, got {track_m!r}", source="track_m")
    if coherence not in ("isotropic", "independent", "identical"):
        raise InputError(f"unknown coherence model {coherence!r} "
                         "(isotropic, independent, identical)", source="coherence")
    if (isinstance(seed, bool) or not isinstance(seed, (int, np.integer))
            or not 0 <= int(seed) <= MAX_SEED):
        raise InputError(f"must be an integer 0..2^63-1, got {seed!r}", source="seed")
    n_lo, n_hi = band_cpm
    n_samples = int(math.ceil(length_m / dx_m - 1e-9)) + 1
    if 2 * n_samples > MAX_SURFACE_VALUES:
        raise InputError(f"{length_m / 1000:.6g} km of two tracks at {dx_m:g} m is "
                         f"{2 * n_samples:,} heights; mjroll keeps surfaces of up to "
                         f"{MAX_SURFACE_VALUES:,} ({MAX_SURFACE_VALUES // 2 * DX_DEFAULT_M / 1000:g}"
                         f" km at {DX_DEFAULT_M:g} m)", source="length_m")
    # An even FFT length, at least the record: the record is one period of the sum.
    n_fft = n_samples + (n_samples % 2)
    period = n_fft * dx_m
    k = np.arange(n_fft // 2 + 1)
    n = k / period
    inband = (n >= n_lo) & (n <= min(n_hi, 0.5 / dx_m)) & (k > 0) & (k < n_fft // 2)
    amp = np.zeros(k.size)
    amp[inband] = np.sqrt(2.0 * iso8608_psd(n[inband], gd0) / period)
    rng = np.random.default_rng(seed)
    phase_l = rng.uniform(0.0, 2.0 * np.pi, k.size)
    phase_r = rng.uniform(0.0, 2.0 * np.pi, k.size)
    left_c = amp * np.exp(1j * phase_l)
    if coherence == "identical":
        right_c = left_c
    elif coherence == "independent":
        right_c = amp * np.exp(1j * phase_r)
    else:
        # the right track's line is the left's turned by +-acos(rho): its amplitude (so its
        # PSD) stays exact, and the cross spectrum's real part is rho times the PSD, the
        # quadrature part cancelling over neighbouring lines (random sign)
        rho = isotropic_coherence(n, track_m)
        sign = np.where(phase_r < np.pi, 1.0, -1.0)
        right_c = amp * np.exp(1j * (phase_l + sign * np.arccos(np.clip(rho, -1.0, 1.0))))
    # irfft of X gives sum_k Re(X_k e^{i 2 pi k j / N}) * 2 / N for 0 < k < N/2
    zl = np.fft.irfft(left_c * (n_fft / 2.0), n_fft)[:n_samples]
    zr = np.fft.irfft(right_c * (n_fft / 2.0), n_fft)[:n_samples]
    z = np.column_stack((zr, zl))  # v increasing: right track first
    z -= z.mean(axis=0)
    src = (f"{label}, w = 2, n0 = 0.1 cycles/m, band {n_lo:g}-{min(n_hi, 0.5 / dx_m):g} "
           f"cycles/m, dx {dx_m:g} m, seed {seed}, {coherence} coherence over {track_m:g} m")
    return TrackProfiles(s0_m, dx_m, (-track_m / 2.0, track_m / 2.0), z,
                         name=label, source=src)


# --- analysis --------------------------------------------------------------------------------
def profile_psd(z_m, dx_m: float, segment_m: float = 204.8):
    """One-sided displacement PSD [m^3] of a profile by Welch's method (Hann window, 50 %
    overlap, segments of about ``segment_m``). Returns ``(n_cpm, Gd_m3)``."""
    from scipy.signal import welch

    z = np.asarray(z_m, dtype=float)
    nper = int(min(z.size, max(16, round(segment_m / dx_m))))
    n, g = welch(z, fs=1.0 / dx_m, window="hann", nperseg=nper, detrend="linear")
    return n[1:], g[1:]


def band_average(n_cpm, g, fraction: int = 3, band_cpm=BAND_ISO_CPM):
    """PSD averaged in 1/``fraction`` octave bands within ``band_cpm`` (ISO 8608 reports
    smoothed spectra). Returns ``(band centres, mean PSD)`` for bands holding lines."""
    lo, hi = band_cpm
    edges = N0_CPM * 2.0 ** (np.arange(-40, 41) / fraction + 0.5 / fraction)
    centres, means = [], []
    for a, b in zip(edges[:-1], edges[1:]):
        if a < lo or b > hi:
            continue
        sel = (n_cpm >= a) & (n_cpm < b)
        if sel.any():
            centres.append(math.sqrt(a * b))
            means.append(float(np.mean(g[sel])))
    return np.array(centres), np.array(means)


def iso8608_fit(z_m, dx_m: float, band_cpm=BAND_ISO_CPM, segment_m: float = 204.8) -> dict:
    """Fit the ISO 8608 law to a measured profile: Welch PSD, third-octave averages within the
    band, least squares in log-log. Returns ``gd0_m3`` (fit with w = 2, which classifies),
    ``road_class``, ``gd0_free_m3`` and ``w_free`` (both fitted)."""
    n, g = profile_psd(z_m, dx_m, segment_m)
    c, m = band_average(n, g, 3, band_cpm)
    if c.size < 3:
        raise InputError("profile too short for an ISO 8608 fit over "
                         f"{band_cpm[0]:g}-{band_cpm[1]:g} cycles/m", source="profile")
    if not np.any(m > 0.0):
        # a plane (a constant grade): no roughness at all, class A's lower limit
        return {"gd0_m3": 0.0, "road_class": "A", "gd0_free_m3": 0.0, "w_free": None}
    keep = m > 0.0
    if keep.sum() < 3:
        raise InputError("too few bands with roughness for an ISO 8608 fit", source="profile")
    x = np.log(c[keep] / N0_CPM)
    y = np.log(m[keep])
    gd0 = float(np.exp(np.mean(y + WAVINESS * x)))
    slope, icpt = np.polyfit(x, y, 1)
    return {"gd0_m3": gd0, "road_class": classify_gd0(gd0), "gd0_free_m3": float(np.exp(icpt)),
            "w_free": float(-slope)}


# --- enveloping ------------------------------------------------------------------------------
#: MF-Swift enveloping defaults (the Magic Formula 6.2 .tir [CONTACT_PATCH] defaults):
#: ELLIPS_SHIFT 0.8 (l_s over the contact length), ELLIPS_LENGTH 1.0 and ELLIPS_HEIGHT 1.0
#: (cam semi-axes over the unloaded radius), ELLIPS_ORDER 1.8 (super-ellipse exponent).
ELLIPS_SHIFT = 0.8
ELLIPS_LENGTH = 1.0
ELLIPS_HEIGHT = 1.0
ELLIPS_ORDER = 1.8


def _pad(z: np.ndarray, m: int) -> np.ndarray:
    # the road continues level at its end heights (OpenCRG border mode "keep last")
    return np.concatenate((np.full(m, z[0]), z, np.full(m, z[-1])))


def envelope_moving_average(z_m, dx_m: float, contact_length_m: float, **_ignored):
    """Effective height and slope of a footprint that follows the road rigidly: the moving
    average of the profile over the contact length ``L`` and its slope ``(z(x + L/2) -
    z(x - L/2)) / L`` (the exact derivative of the average).

    Parameters: ``z_m`` profile [m] sampled every ``dx_m`` [m]; ``contact_length_m`` = 2a [m].
    Returns ``(height_m, slope)`` arrays of the profile's length. A sinusoid of wavelength
    ``lambda`` is scaled by ``sinc(L / lambda)`` (zero at ``lambda = L``).
    Alternative: :func:`envelope_tandem_cam` (same signature).
    """
    z = np.asarray(z_m, dtype=float)
    half = max(1, int(round(0.5 * contact_length_m / dx_m)))
    zp = _pad(z, half + 1)
    c = np.concatenate(([0.0], np.cumsum(zp)))
    n = z.size
    j = np.arange(n) + half + 1          # index of sample i in zp
    # average over samples j-half .. j+half (trapezoid ends, so the width is 2 half dx)
    s = c[j + half + 1] - c[j - half]
    avg = (s - 0.5 * (zp[j - half] + zp[j + half])) / (2 * half)
    slope = (zp[j + half] - zp[j - half]) / (2 * half * dx_m)
    return avg, slope


def cam_envelope(z_m, dx_m: float, a_e_m: float, b_e_m: float, c_e: float = ELLIPS_ORDER):
    """Bottom height [m] of a super-ellipse cam ``|x/a_e|^c + |z/b_e|^c = 1`` lowered onto the
    profile at every sample: ``max_xi [z(x + xi) + b_e (1 - |xi/a_e|^c)^(1/c)] - b_e``
    (Schmeitz et al. 2004). Equal to the profile where it is flat on the cam's scale."""
    z = np.asarray(z_m, dtype=float)
    m = int(math.floor(a_e_m / dx_m))
    xi = np.arange(-m, m + 1) * dx_m
    lift = b_e_m * (1.0 - np.minimum(np.abs(xi / a_e_m), 1.0) ** c_e) ** (1.0 / c_e) - b_e_m
    zp = _pad(z, m)
    n = z.size
    out = np.full(n, -np.inf)
    for j in range(2 * m + 1):
        np.maximum(out, zp[j:j + n] + lift[j], out=out)
    return out


def envelope_tandem_cam(z_m, dx_m: float, contact_length_m: float, *,
                        radius_m: float = 0.367, ellips_length: float = ELLIPS_LENGTH,
                        ellips_height: float = ELLIPS_HEIGHT, ellips_order: float = ELLIPS_ORDER,
                        ellips_shift: float = ELLIPS_SHIFT):
    """Effective height and slope by the tandem elliptical cam of Schmeitz & Pacejka (2004).

    Two cams of semi-axes ``a_e = ellips_length * radius_m`` (along the road) and ``b_e =
    ellips_height * radius_m`` and order ``c_e = ellips_order`` rest on the road at ``x -
    l_s/2`` and ``x + l_s/2``, ``l_s = ellips_shift * contact_length_m``; with ``w_r``, ``w_f``
    their bottom heights (:func:`cam_envelope`)::

        height(x) = (w_f + w_r) / 2,        slope(x) = (w_f - w_r) / l_s

    Defaults are the MF-Swift .tir defaults (ELLIPS_*), radius the paper's 235/75 R15 tyre
    (0.367 m). The slope integrates exactly to the height change over a step. Returns
    ``(height_m, slope)``. Alternative: :func:`envelope_moving_average`.
    """
    z = np.asarray(z_m, dtype=float)
    w = cam_envelope(z, dx_m, ellips_length * radius_m, ellips_height * radius_m, ellips_order)
    ls = ellips_shift * contact_length_m
    half = max(1, int(round(0.5 * ls / dx_m)))
    wp = _pad(w, half)
    n = z.size
    wr = wp[:n]
    wf = wp[2 * half:2 * half + n]
    return 0.5 * (wf + wr), (wf - wr) / (2 * half * dx_m)


ENVELOPES = {"tandem": envelope_tandem_cam, "average": envelope_moving_average}


def effective_profiles(profiles: TrackProfiles, contact_length_m: float,
                       method: str = "tandem", **kw) -> tuple[np.ndarray, np.ndarray]:
    """Effective height and slope of every track (arrays of ``profiles.z_m``'s shape), by
    ``method`` (``"tandem"``, ``"average"`` or ``"point"``, the raw profile and its
    gradient)."""
    z = profiles.z_m
    if method == "point":
        return z.copy(), np.gradient(z, profiles.ds_m, axis=0)
    if method not in ENVELOPES:
        raise InputError(f"unknown enveloping method {method!r} (tandem, average, point)",
                         source="envelope")
    if not (math.isfinite(contact_length_m) and contact_length_m > 0.0):
        raise InputError(f"must be positive, got {contact_length_m!r}",
                         source="contact_length_m")
    fn = ENVELOPES[method]
    h = np.empty_like(z)
    d = np.empty_like(z)
    for k in range(z.shape[1]):
        h[:, k], d[:, k] = fn(z[:, k], profiles.ds_m, contact_length_m, **kw)
    return h, d


# --- files -----------------------------------------------------------------------------------
def write_profiles_csv(path, profiles: TrackProfiles) -> None:
    """Write two-track profiles as CSV (``distance_m, z_right_m, z_left_m``; the track width
    in a ``# track_m = ...`` comment line), atomically."""
    from mjroll.output import atomic_path

    if profiles.v_m.size != 2:
        raise InputError("the profile CSV holds two tracks; write a grid as .crg",
                         source=str(path))
    track = float(profiles.v_m[1] - profiles.v_m[0])
    centre = float(profiles.v_m[1] + profiles.v_m[0]) / 2.0
    lines = [f"# {profiles.source or profiles.name}",
             f"# track_m = {track:.4f}", f"# centre_m = {centre:.4f}",
             "distance_m,z_right_m,z_left_m"]
    for s, (zr, zl) in zip(profiles.s_m, profiles.z_m):
        lines.append(f"{s:.4f},{zr:.7f},{zl:.7f}")
    with atomic_path(path) as tmp:
        tmp.write_text("\n".join(lines) + "\n", encoding="utf-8")


def read_profiles_csv(path, track_m: float = 1.6) -> TrackProfiles:
    """Read a two-track profile CSV (:func:`write_profiles_csv`): evenly spaced
    ``distance_m`` and ``z_right_m``, ``z_left_m`` [m]; the ``# track_m = ...`` comment (else
    ``track_m``) places the tracks at -B/2 and +B/2. Problems name the file and line."""
    import csv as _csv
    from pathlib import Path

    path = Path(path)
    src = str(path)
    try:
        lines = path.read_text(encoding="utf-8-sig").splitlines()
    except (OSError, UnicodeDecodeError) as exc:
        reason = exc.strerror if isinstance(exc, OSError) and exc.strerror else str(exc)
        raise InputError(f"cannot read profile file: {reason}", source=src) from None
    centre = 0.0
    rows = []
    header = None
    for no, ln in enumerate(lines, 1):
        t = ln.strip()
        if not t:
            continue
        if t.startswith("#"):
            key, _, val = t[1:].partition("=")
            if key.strip() in ("track_m", "centre_m"):
                try:
                    x = float(val)
                except ValueError:
                    raise InputError(f"{key.strip()} {val.strip()!r} is not a number",
                                     source=src, where=f"line {no}") from None
                if key.strip() == "track_m":
                    track_m = x
                else:
                    centre = x
            continue
        cells = [c.strip() for c in next(_csv.reader([t]))]
        if header is None:
            header = cells
            if header != ["distance_m", "z_right_m", "z_left_m"]:
                raise InputError(f"header {header}, expected distance_m,z_right_m,z_left_m",
                                 source=src, where=f"line {no}")
            continue
        if len(cells) != 3:
            raise InputError(f"{len(cells)} cells, expected 3", source=src, where=f"line {no}")
        try:
            vals = [float(c) for c in cells]
        except ValueError:
            raise InputError(f"not a number in {cells}", source=src, where=f"line {no}") from None
        if not all(math.isfinite(v) for v in vals):
            raise InputError("a value is not finite", source=src, where=f"line {no}")
        rows.append((no, vals))
    if len(rows) < 2:
        raise InputError(f"{len(rows)} data row(s); a profile needs at least two", source=src)
    d = np.array([r[1][0] for r in rows])
    step = np.diff(d)
    ds = float(step[0])
    bad = np.flatnonzero(np.abs(step - ds) > 1e-3 * ds)
    if ds <= 0.0 or bad.size:
        k = int(bad[0]) + 1 if bad.size else 1
        raise InputError(f"distance_m must be evenly spaced ({ds:g} m), got "
                         f"{step[k - 1]:g} m", source=src, where=f"line {rows[k][0]}")
    if not (math.isfinite(track_m) and track_m > 0.0):
        raise InputError(f"track_m must be positive, got {track_m!r}", source=src)
    z = np.array([[r[1][1], r[1][2]] for r in rows])
    return TrackProfiles(float(d[0]), ds, (centre - track_m / 2.0, centre + track_m / 2.0), z,
                         name=path.stem, source=src)


def roughness_for_route(route, road_class: str, *, seed: int = 1, track_m: float = 1.6,
                        margin_m: float = 20.0, **kw) -> TrackProfiles:
    """ISO 8608 profiles covering ``route`` plus ``margin_m`` at both ends (so that the
    enveloping filters see road beyond the ends)."""
    return iso8608_profiles(road_class, route.length_m + 2.0 * margin_m, seed=seed,
                            track_m=track_m, s0_m=-margin_m, **kw)
