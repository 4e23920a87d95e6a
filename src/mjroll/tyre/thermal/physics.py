"""The heat-transfer physics of the tyre thermal model, in SI units.

One plain, vectorised function per mechanism, each docstring with its parameters, units,
equation and source (convection, radiation, contact conduction to the road, the gas law,
the rolling-resistance factors); the thermal parameters of the 235/75 R15 on its wheel
(:class:`ThermalParams`, sources in docs/thermal.md) and the conductance network they give
(:func:`conductances`); the trapezoidal step of the tyre and wheel nodes
(:func:`step_trapezoidal`); the closed-form steady state and time constants the checks use
(:func:`equilibrium`, :func:`time_constants`). The model these make:
:mod:`mjroll.tyre.thermal`.
"""

from __future__ import annotations

import functools
import math
from dataclasses import asdict, dataclass

import numpy as np

from mjroll.errors import InputError
from mjroll.tyre.base import ISO_PRESSURE_PA, STATIC_LOAD_FRONT_N, UNLOADED_RADIUS_M

ZERO_C_K = 273.15
#: Standard atmosphere (ISO 2533), Pa.
P_ATM_PA = 101325.0
#: Dry air: specific gas constant and isochoric specific heat at 300 K (Incropera, DeWitt,
#: Bergman, Lavine, Fundamentals of Heat and Mass Transfer, 6th ed. 2007, Table A.4).
R_AIR_J_PER_KGK = 287.05
CV_AIR_J_PER_KGK = 718.0
#: Air at 300 K for the convection correlation (same table): conductivity, kinematic
#: viscosity, Prandtl number.
K_AIR_W_PER_MK = 0.0263
NU_AIR_M2_PER_S = 15.89e-6
PR_AIR = 0.707
STEFAN_BOLTZMANN = 5.670374419e-8

#: ISO 28580 / UN R117 temperature correction of C1 (passenger) tyres:
#: F_r,25 = F_r [1 + K_t (t_amb - 25)], valid for 20-30 degC.
ISO_KT_PER_K = 0.008
ISO_AMBIENT_C = 25.0
ISO_WARMUP_S = 1800.0            # C1: 30 min at the test speed before the measurement
ISO_KT_RANGE_C = (20.0, 30.0)

DEFAULT_RATE_HZ = 0.25
WHEEL_NAMES = ("FL", "FR", "RL", "RR")

# Geometry of the 235/75 R15 on a 15 x 7 in rim (ETRTO designation): unloaded radius, rim
# radius 7.5 in, section width, the EBM's tread width, rim width 7 in.
RIM_RADIUS_M = 0.1905
SECTION_WIDTH_M = 0.235
TREAD_WIDTH_M = 0.18
RIM_WIDTH_M = 0.178


# ---------------------------------------------------------------------------------------
# The physics, one vectorised function each
# ---------------------------------------------------------------------------------------

def flat_plate_beta(length_m, exponent=0.8, k_air=K_AIR_W_PER_MK, nu_air=NU_AIR_M2_PER_S,
                    prandtl=PR_AIR):
    """Coefficient beta of h = beta V^q from the turbulent flat-plate correlation.

    Parameters
    ----------
    length_m : characteristic length L of the surface [m] (the air's path over it)
    exponent : q, the Reynolds exponent (0.8 for a turbulent boundary layer) [-]
    k_air, nu_air, prandtl : air conductivity [W/(m K)], kinematic viscosity [m^2/s], Pr [-]

    Returns beta [W/(m^2 K (m/s)^q)] such that h = beta V^q for V in m/s.

    Equation: Nu_L = 0.037 Re_L^(4/5) Pr^(1/3) (Incropera et al. 2007, eq. 7.38), so
    h = 0.037 k Pr^(1/3) nu^(-0.8) L^(-0.2) V^0.8. Mars and Luchini (Tire Sci. Technol. 27(3),
    1999) write the tyre's coefficient in this form, h = h0 + beta V^q.
    """
    return (0.037 * k_air * prandtl ** (1.0 / 3.0) * nu_air ** (-exponent)
            * np.asarray(length_m, float) ** (exponent - 1.0))


def convection_coefficient(speed_mps, h0_W_per_m2K, beta, exponent=0.8):
    """Heat-transfer coefficient of a rolling tyre's surface, h = h0 + beta |V|^q.

    Parameters
    ----------
    speed_mps : rolling speed [m/s] (magnitude used)
    h0_W_per_m2K : coefficient at standstill (radiation and natural convection) [W/(m^2 K)]
    beta : [W/(m^2 K (m/s)^q)], see :func:`flat_plate_beta`
    exponent : q [-]

    Returns h [W/(m^2 K)]. Reference: Mars and Luchini, "An analytical model for the
    transient rolling resistance behavior of tires", Tire Sci. Technol. 27(3), 1999 (their
    h = h0 + beta V^q); Luchini and Popio, Tire Sci. Technol. 35(2), 2007.
    """
    v = np.abs(np.asarray(speed_mps, float))
    return h0_W_per_m2K + beta * v ** exponent


def radiation_coefficient(temp_K, emissivity=0.95):
    """Linearised radiation coefficient h_r = 4 eps sigma T^3 [W/(m^2 K)] (Incropera et al.
    2007, eq. 1.9), for a surface at ``temp_K`` [K] seeing surroundings near it."""
    return 4.0 * emissivity * STEFAN_BOLTZMANN * np.asarray(temp_K, float) ** 3


def effusivity(conductivity_W_per_mK, density_kg_per_m3, specific_heat_J_per_kgK):
    """Thermal effusivity e = sqrt(k rho c) [W s^0.5 / (m^2 K)]."""
    return np.sqrt(conductivity_W_per_mK * density_kg_per_m3 * specific_heat_J_per_kgK)


def road_contact_conductance(speed_mps, contact_half_length_m, contact_width_m,
                             net_fraction, effusivity_pair):
    """Conductance tread surface -> road of a rolling tyre [W/K].

    Each tread element touches fresh road for t_c = 2a / V. Two semi-infinite bodies brought
    into contact exchange q(t) = e* dT / sqrt(pi t), e* = e1 e2 / (e1 + e2) (Carslaw and
    Jaeger, Conduction of Heat in Solids, 2nd ed. 1959, sec. 2.15); over the contact time the
    mean flux is 2 e* dT / sqrt(pi t_c), on the rubber's share ``net_fraction`` of the
    contact area 2a w::

        G_road = 2a w f_net 2 e* sqrt(V / (2 pi a))

    so the road takes more heat with speed and with the footprint length, as in the
    tyre-road coefficient of Cattani, Cattani and Magrini (Appl. Sci. 13, 11996, 2023). Zero
    at standstill (a stationary contact's flux decays to nothing).

    Parameters
    ----------
    speed_mps : rolling speed [m/s]; contact_half_length_m : a [m];
    contact_width_m : w [m]; net_fraction : 1 - void ratio of the tread [-];
    effusivity_pair : e* [W s^0.5/(m^2 K)] (:func:`effusivity`)
    """
    v = np.abs(np.asarray(speed_mps, float))
    a = np.asarray(contact_half_length_m, float)
    with np.errstate(divide="ignore", invalid="ignore"):
        g = (2.0 * a * contact_width_m * net_fraction * 2.0 * effusivity_pair
             * np.sqrt(v / (2.0 * math.pi * np.where(a > 0, a, 1.0))))
    return np.where(a > 0, g, 0.0)


def rr_temperature_factor(temp_K, temp_ref_K, sensitivity_per_K):
    """Rolling-resistance multiplier of the tyre temperature, exp(-a (T - T_ref)) [-].

    Parameters: ``temp_K`` tyre (tread/carcass) temperature [K]; ``temp_ref_K`` the
    temperature at which the tyre model holds (:func:`iso_reference`) [K];
    ``sensitivity_per_K`` a [1/K]. Reference: Mars and Luchini 1999 (rolling resistance
    falling exponentially with the tyre temperature); a is set from ISO 28580's Kt
    (:func:`calibrate_sensitivity`). Alternative: none here (the pressure factor is
    :func:`rr_pressure_factor`).
    """
    return np.exp(-sensitivity_per_K * (np.asarray(temp_K, float) - temp_ref_K))


def inflation_pressure_Pa(gas_temp_K, set_pressure_Pa, set_temp_K, p_atm_Pa=P_ATM_PA):
    """Gauge inflation pressure of a sealed tyre at constant volume [Pa].

    Ideal gas, fixed mass and volume: p_abs / T is constant, so
    p = (p_set + p_atm) T_g / T_set - p_atm, with ``set_pressure_Pa`` the gauge pressure set
    at the gas temperature ``set_temp_K`` [K] (the tyre's cold inflation). The volume change
    of the carcass with pressure (about 1-2 % per bar) is neglected.
    """
    return (set_pressure_Pa + p_atm_Pa) * np.asarray(gas_temp_K, float) / set_temp_K - p_atm_Pa


def rr_pressure_factor(pressure_Pa, pressure_ref_Pa, exponent):
    """Rolling-resistance multiplier of the inflation pressure, (p / p_ref)^beta [-].

    ``exponent`` beta is the tyre model's own (SAE J2452: F_r ~ P^a; MF6.1: (p/p0)^QSY8;
    -0.4 typical, Grover SAE 980251, 1998). Gauge pressures [Pa].
    """
    return (np.asarray(pressure_Pa, float) / pressure_ref_Pa) ** exponent


# ---------------------------------------------------------------------------------------
# Parameters of the 235/75 R15
# ---------------------------------------------------------------------------------------

@dataclass(frozen=True)
class ThermalParams:
    """Thermal parameters of one 235/75 R15 tyre on its wheel (SI). Sources and derivations
    in docs/thermal.md; the areas and the volume follow from the geometry constants of this
    module (``RIM_RADIUS_M``, ...)."""

    # tyre: 12.5-14.5 kg for 235/75 R15 SL passenger/SUV tyres (manufacturers' data
    # sheets); composite specific heat from the mass shares of a passenger tyre (rubber 41 %,
    # carbon black and silica 28 %, steel 14 %, textile 4 %, oils and chemicals 13 %) and the
    # constituents' specific heats (docs/thermal.md)
    tyre_mass_kg: float = 13.0
    tyre_specific_heat_J_per_kgK: float = 1290.0
    # filled tread/carcass compound: conductivity 0.2-0.3 W/(m K), density 1100-1200 kg/m^3
    rubber_conductivity_W_per_mK: float = 0.25
    rubber_density_kg_per_m3: float = 1150.0
    # conduction paths from the heated mass to the surfaces: half the 12 mm tread + belt
    # package, half the 6 mm sidewall, the 3 mm liner + ply
    tread_conduction_m: float = 0.006
    sidewall_conduction_m: float = 0.003
    liner_conduction_m: float = 0.003
    # outside air: h = h0 + beta V^q; h0 = radiation (4 eps sigma T^3 = 6.4 at 310 K, eps
    # 0.95) + natural convection (~4); beta from the flat plate over half the circumference
    h0_W_per_m2K: float = 10.0
    convection_exponent: float = 0.8
    convection_length_m: float = math.pi * UNLOADED_RADIUS_M
    # multiplier on the flat plate's beta: the correlation is one estimate of a rolling
    # tyre's forced convection (McAdams' wind formula gives a coefficient within 25 % of
    # it, docs/thermal.md); 1 is the flat plate itself
    convection_factor: float = 1.0
    # inside the cavity: the air is dragged round at a fraction of V; one coefficient
    # [chosen, order of forced convection at a few m/s]
    inner_h_W_per_m2K: float = 20.0
    # road: asphalt concrete k 1.2 W/(m K), rho 2350 kg/m^3, c 900 J/(kg K) (measured
    # 0.8-2 W/(m K)); the tread's rubber share of its footprint (void ratio ~0.3)
    road_conductivity_W_per_mK: float = 1.2
    road_density_kg_per_m3: float = 2350.0
    road_specific_heat_J_per_kgK: float = 900.0
    tread_net_fraction: float = 0.7
    # contact half-length against load: the EBM's brush law a ~ Fz^(1/3) through the
    # footprint 2a = Fz / (p w) = 133 mm at the static front load (docs/ebm.md)
    contact_half_length_ref_m: float = 0.5 * STATIC_LOAD_FRONT_N / (ISO_PRESSURE_PA * TREAD_WIDTH_M)
    contact_load_ref_N: float = STATIC_LOAD_FRONT_N
    # wheel: 15 x 7 in aluminium wheel of a midsize SUV, 9-11 kg; aluminium c = 900
    wheel_mass_kg: float = 10.0
    wheel_specific_heat_J_per_kgK: float = 900.0
    wheel_area_m2: float = 0.35       # its surface washed by the outside air (face, barrel)
    wheel_exposure: float = 0.5       # the wheel house shelters it: h(V) x 0.5 [chosen]
    # gas: cavity volume of the 235/75 R15, from the geometry (docs/thermal.md)
    cavity_volume_m3: float = 0.050
    # rolling resistance sensitivity to the tyre temperature, 1/K: set so that the model's
    # ambient correction of the ISO 28580 test equals Kt = 0.008 /K (calibrate_sensitivity;
    # regenerate with python -m mjroll.tyre.thermal --calibrate)
    rr_sensitivity_per_K: float = 0.0111831

    # The derived quantities below are computed once per parameter set and kept in the
    # instance's __dict__ (functools.cached_property: allowed on a frozen dataclass, and
    # left out of its fields, equality and hash): a run asks for them several times.
    def validate(self) -> None:
        if self.__dict__.get("_valid"):
            return
        for name, value in asdict(self).items():
            if not (isinstance(value, (int, float)) and math.isfinite(value)):
                raise InputError("must be a finite number", source=f"thermal.{name}")
            if name != "rr_sensitivity_per_K" and value <= 0:
                raise InputError("must be > 0", source=f"thermal.{name}")
        if not 0 < self.tread_net_fraction <= 1:
            raise InputError("must be in (0, 1]", source="thermal.tread_net_fraction")
        self.__dict__["_valid"] = True

    # -- derived quantities -------------------------------------------------------------
    @property
    def tyre_heat_capacity_J_per_K(self) -> float:
        return self.tyre_mass_kg * self.tyre_specific_heat_J_per_kgK

    @property
    def wheel_heat_capacity_J_per_K(self) -> float:
        return self.wheel_mass_kg * self.wheel_specific_heat_J_per_kgK

    @property
    def tread_area_m2(self) -> float:
        return 2.0 * math.pi * UNLOADED_RADIUS_M * TREAD_WIDTH_M

    @property
    def side_area_m2(self) -> float:
        """Both sidewalls and the shoulders beyond the tread."""
        return (2.0 * math.pi * (UNLOADED_RADIUS_M ** 2 - RIM_RADIUS_M ** 2)
                + 2.0 * math.pi * UNLOADED_RADIUS_M * (SECTION_WIDTH_M - TREAD_WIDTH_M))

    @property
    def inner_area_m2(self) -> float:
        """Inner liner (the outer surface less the rim seat)."""
        return self.tread_area_m2 + self.side_area_m2

    @property
    def rim_area_m2(self) -> float:
        return 2.0 * math.pi * RIM_RADIUS_M * RIM_WIDTH_M

    @functools.cached_property
    def convection_beta(self) -> float:
        return float(self.convection_factor
                     * flat_plate_beta(self.convection_length_m, self.convection_exponent))

    @functools.cached_property
    def effusivity_pair(self) -> float:
        e_r = effusivity(self.rubber_conductivity_W_per_mK, self.rubber_density_kg_per_m3,
                         self.tyre_specific_heat_J_per_kgK)
        e_a = effusivity(self.road_conductivity_W_per_mK, self.road_density_kg_per_m3,
                         self.road_specific_heat_J_per_kgK)
        return float(e_r * e_a / (e_r + e_a))

    def fixed_conductances(self) -> tuple[float, float, float, float, float]:
        """Speed-independent conductances [W/K]: tread conduction, sidewall conduction,
        tyre -> gas, gas -> wheel, and the wheel's exposed h-area factor [m^2]."""
        return self._fixed_conductances

    @functools.cached_property
    def _fixed_conductances(self) -> tuple[float, float, float, float, float]:
        k = self.rubber_conductivity_W_per_mK
        g_tc = k * self.tread_area_m2 / self.tread_conduction_m
        g_sc = k * self.side_area_m2 / self.sidewall_conduction_m
        g_lc = k * self.inner_area_m2 / self.liner_conduction_m
        g_in = self.inner_h_W_per_m2K * self.inner_area_m2
        g_tg = 1.0 / (1.0 / g_lc + 1.0 / g_in)
        g_gw = self.inner_h_W_per_m2K * self.rim_area_m2
        return g_tc, g_sc, g_tg, g_gw, self.wheel_exposure * self.wheel_area_m2


#: The shipped parameters, one instance (frozen), so that what is derived from them (the
#: validation, the conductances, the calibration point) is computed once per process.
DEFAULT_PARAMS = ThermalParams()


def contact_half_length_m(fz_N, params: ThermalParams):
    """Contact half-length for the road conduction: a = a_ref (Fz / Fz_ref)^(1/3) (the brush
    on a rigid ring, Fz = (2/3) k a^3 / R0, through the reference footprint) [m]."""
    fz = np.maximum(np.asarray(fz_N, float), 0.0)
    return params.contact_half_length_ref_m * (fz / params.contact_load_ref_N) ** (1.0 / 3.0)


def conductances(speed_mps, fz_N, params: ThermalParams) -> dict:
    """All conductances [W/K] at a speed and load (arrays broadcast).

    Keys: ``tread`` (tyre -> outside through the tread), ``side``, ``out`` (their sum),
    ``tyre_gas``, ``gas_wheel``, ``wheel_air``, and the parts of the tread path:
    ``tread_conduction``, ``tread_air``, ``road`` (from the tread surface).
    """
    g_tc, g_sc, g_tg, g_gw, wheel_ha = params.fixed_conductances()
    h = convection_coefficient(speed_mps, params.h0_W_per_m2K, params.convection_beta,
                               params.convection_exponent)
    g_road = road_contact_conductance(speed_mps, contact_half_length_m(fz_N, params),
                                      TREAD_WIDTH_M, params.tread_net_fraction,
                                      params.effusivity_pair)
    g_ta = h * params.tread_area_m2
    g_surf = g_ta + g_road
    g_tread = g_tc * g_surf / (g_tc + g_surf)
    g_side = g_sc * h * params.side_area_m2 / (g_sc + h * params.side_area_m2)
    return {"tread": g_tread, "side": g_side, "out": g_tread + g_side,
            "tyre_gas": np.full_like(h, g_tg), "gas_wheel": np.full_like(h, g_gw),
            "wheel_air": h * wheel_ha, "tread_conduction": np.full_like(h, g_tc),
            "tread_air": g_ta, "road": g_road}


def gas_heat_capacity_J_per_K(params: ThermalParams, set_pressure_Pa, set_temp_K):
    """C_g = m c_v of the inflation air, m = (p_set + p_atm) V / (R T_set): 131 J/K at
    210 kPa and 25 degC, 0.8 % of the tyre's (why the gas is treated as quasi-steady)."""
    m = (set_pressure_Pa + P_ATM_PA) * params.cavity_volume_m3 / (R_AIR_J_PER_KGK * set_temp_K)
    return m * CV_AIR_J_PER_KGK


# ---------------------------------------------------------------------------------------
# Integration: the trapezoidal rule on the tyre-wheel pair
# ---------------------------------------------------------------------------------------

def step_trapezoidal(th_t, th_w, q_W, dt_s, g_out, g_tw, g_wa, c_t, c_w):
    """One trapezoidal (Crank-Nicolson) step of the two massive nodes -> (th_t, th_w).

    With theta^+ the new values and theta^m = (theta + theta^+) / 2::

        C_t (th_t^+ - th_t) / dt = Q - G_out th_t^m - G_tw (th_t^m - th_w^m)
        C_w (th_w^+ - th_w) / dt = G_tw (th_t^m - th_w^m) - G_wa th_w^m

    a 2 x 2 linear system. Summing the rows: C_t dth_t + C_w dth_w + dt (G_out th_t^m
    + G_wa th_w^m) = Q dt, the heat balance holds exactly at every step; the scheme is
    second order and A-stable (without oscillation for dt < 2 tau).
    """
    kt, kw = c_t / dt_s, c_w / dt_s
    h = 0.5 * g_tw
    a11 = kt + 0.5 * g_out + h
    a22 = kw + h + 0.5 * g_wa
    b1 = (kt - 0.5 * g_out - h) * th_t + h * th_w + q_W
    b2 = h * th_t + (kw - h - 0.5 * g_wa) * th_w
    det = a11 * a22 - h * h
    return (b1 * a22 + h * b2) / det, (a11 * b2 + h * b1) / det


# ---------------------------------------------------------------------------------------
# Analytic equilibrium and time constants (for checks and docs)
# ---------------------------------------------------------------------------------------

def equilibrium(speed_mps: float, fz_N: float, heat_ref_W: float, ambient_c: float,
                temp_ref_K: float, params: ThermalParams | None = None,
                sensitivity_per_K: float | None = None) -> dict:
    """Steady state at constant speed and load with heat Q = Q_ref exp(-a (T_t - T_ref))
    (the temperature feedback; no pressure term): closed form by the Lambert W function.

    The chain's steady state: th_w = G_gw th_g / (G_gw + G_wa),
    th_g = G_tg th_t / (G_tg + G_gw G_wa / (G_gw + G_wa)), and G_eff th_t = Q with
    G_eff = G_out + G_tg (1 - th_g / th_t). With Q = Q0 exp(-a th_t),
    Q0 = Q_ref exp(-a (T_amb - T_ref)): a th_t = W(a Q0 / G_eff).
    Returns temperatures [K] and the heat [W].
    """
    params = params or ThermalParams()
    a = params.rr_sensitivity_per_K if sensitivity_per_K is None else sensitivity_per_K
    g = conductances(speed_mps, fz_N, params)
    g_out, g_tg, g_gw, g_wa = (float(g[k]) for k in ("out", "tyre_gas", "gas_wheel",
                                                     "wheel_air"))
    g_gwa = g_gw * g_wa / (g_gw + g_wa)
    ratio_g = g_tg / (g_tg + g_gwa)
    g_eff = g_out + g_tg * (1.0 - ratio_g)
    amb = ambient_c + ZERO_C_K
    q0 = heat_ref_W * math.exp(-a * (amb - temp_ref_K))
    if a == 0.0:
        th_t = q0 / g_eff
    else:
        th_t = lambert_w(a * q0 / g_eff) / a
    th_g = ratio_g * th_t
    th_w = g_gw * th_g / (g_gw + g_wa)
    return {"tyre_temp_K": amb + th_t, "gas_temp_K": amb + th_g, "wheel_temp_K": amb + th_w,
            "heat_W": q0 * math.exp(-a * th_t), "conductance_W_per_K": g_eff}


def lambert_w(x: float) -> float:
    """Principal branch of the Lambert W function for x >= 0 (Halley's iteration)."""
    if x < 0:
        raise ValueError("lambert_w: x must be >= 0")
    w = math.log1p(x)
    for _ in range(50):
        ew = math.exp(w)
        f = w * ew - x
        step = f / (ew * (w + 1.0) - (w + 2.0) * f / (2.0 * w + 2.0))
        w -= step
        if abs(step) < 1e-15 * (1.0 + abs(w)):
            break
    return w


def time_constants(speed_mps: float, fz_N: float, heat_W: float,
                   params: ThermalParams | None = None,
                   sensitivity_per_K: float | None = None) -> np.ndarray:
    """Time constants [s] of the linearised tyre-wheel pair at a speed and load, slowest
    first: -1/lambda of the eigenvalues of C^-1 (-G + dQ/dtheta), where the temperature
    feedback dQ/dth_t = -a Q (Q the heat at the operating point) stiffens the tyre node.
    (The pressure feedback is left out; the massless gas has no time constant.)"""
    params = params or ThermalParams()
    a = params.rr_sensitivity_per_K if sensitivity_per_K is None else sensitivity_per_K
    g = conductances(speed_mps, fz_N, params)
    g_out, g_wa = float(g["out"]), float(g["wheel_air"])
    _, _, g_tg, g_gw, _ = params.fixed_conductances()
    g_tw = g_tg * g_gw / (g_tg + g_gw)
    c = np.array([params.tyre_heat_capacity_J_per_K, params.wheel_heat_capacity_J_per_K])
    m = np.array([[-(g_out + g_tw) - a * heat_W, g_tw],
                  [g_tw, -(g_tw + g_wa)]]) / c[:, None]
    lam = np.linalg.eigvals(m)
    return np.sort(-1.0 / lam.real)[::-1]
