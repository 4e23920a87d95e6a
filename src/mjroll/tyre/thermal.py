"""Tyre temperature and inflation pressure over a cycle: a lumped thermal model per wheel.

Every tyre model of :mod:`mjroll.tyre` returns the rolling loss of a tyre at its test-bench
operating temperature (the ISO 28580 state). A cycle starts from a cold soak and is short,
so the tyres warm up while it runs. This module follows a tyre's temperature and inflation
pressure from the loss power the tyre model dissipates, and feeds back a per-wheel
multiplier ``s`` on the rolling resistance and its loss (hysteresis and vertical damping;
the slip losses are left as they are).

Nodes (per wheel; theta = T - T_amb, SI units, K)::

    tyre  (tread and carcass)  C_t dth_t/dt = Q - G_out(V) th_t - G_tw (th_t - th_w)
    wheel (rim and disc)       C_w dth_w/dt = G_tw (th_t - th_w) - G_wa(V) th_w
    gas   (inflation air)      th_g = (G_tg th_t + G_gw th_w) / (G_tg + G_gw)

with G_tw = G_tg G_gw / (G_tg + G_gw): the gas sits between the inner liner (G_tg) and the
rim well (G_gw). Its heat capacity is 0.8 % of the tyre's and its own time constant about
6 s, so it is quasi-steady (a node without mass) on the minutes the tyre and the wheel take.

* heat input Q: the whole loss power of the tyre model (rolling, side slip, camber),
  ``Q = s P_rr + P_slip``;
* tyre to outside, G_out = G_tread + G_side: through the tread (conduction over
  ``tread_conduction_m``) to its surface, which is cooled by the air (h(V) A_tread) and by
  the road (:func:`road_contact_conductance`); through the sidewalls (conduction over
  ``sidewall_conduction_m``) to the air (h(V) A_side);
* h(V) = h0 + beta V^q, the speed-dependent heat-transfer coefficient of Mars and Luchini
  (Tire Sci. Technol. 27(3), 1999); beta and q = 0.8 from the turbulent flat-plate
  correlation (:func:`flat_plate_beta`), h0 = radiation plus natural convection;
* gas: heated by the inner liner (conduction, then h_in A_in), cooling into the rim well
  (h_in A_rim), constant volume: p = (p_set + p_atm) T_g / T_set - p_atm
  (:func:`inflation_pressure_Pa`);
* multiplier s = exp(-a (T_t - T_ref)) (p / p_ref)^beta_p (:func:`rr_temperature_factor`,
  :func:`rr_pressure_factor`): a the tyre-temperature sensitivity, beta_p the tyre model's
  own pressure exponent (``TyreModel.pressure_exponent``: J2452's ``a``, MF6.1's QSY8,
  -0.4 for the EBM and the constant model).

Calibration (:func:`iso_reference`): the ISO 28580 test of a C1 tyre (80 km/h, 80 % of the
load-index load, 210 kPa set cold at a 25 degC ambient, capped, 30 min warm-up) returns the
tyre model's ISO coefficient: T_ref and p_ref are the tyre temperature and the pressure after
that warm-up, found as a fixed point. The sensitivity a is set so that the model's own
ambient correction of that test equals ISO 28580's Kt = 0.008 /K for C1 tyres
(:func:`calibrate_sensitivity`, ``python -m mjroll.tyre.thermal --calibrate``).

Integration: the trapezoidal rule (Crank-Nicolson) at a slow fixed rate, default 0.25 Hz
(the two time constants at 80 km/h are about 4 and 9 min, docs/thermal.md): second order,
A-stable, and it keeps the energy balance exact, heat stored + heat rejected = heat input,
step by step; the multiplier of a step is taken at the step's midpoint, extrapolated from
the last two states. :class:`WheelThermal` is the per-wheel state for a simulation loop
(``update(dt, heat_J, speed, load) -> multipliers``); :func:`integrate` runs the same steps on
a whole recorded series (the half-car, and the counterfactual warm/conventional runs).
Equations, parameters and sources: docs/thermal.md.
"""

# ruff: noqa: PLR1730
# (hot path: plain ifs beat min()/max() in CPython)

from __future__ import annotations

import argparse
import array
import functools
import math
import time
from dataclasses import asdict, dataclass, replace
from types import SimpleNamespace

import numpy as np

from mjroll.errors import InputError
from mjroll.tyre.base import (
    ISO_LOAD_N,
    ISO_PRESSURE_PA,
    ISO_SPEED_MPS,
    STATIC_LOAD_FRONT_N,
    UNLOADED_RADIUS_M,
)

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
        return float(flat_plate_beta(self.convection_length_m, self.convection_exponent))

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


@dataclass(frozen=True)
class IsoReference:
    """The tyre's state after the ISO 28580 warm-up (the calibration point)."""

    tyre_temp_K: float
    gas_temp_K: float
    wheel_temp_K: float
    pressure_Pa: float          # gauge, capped inflation (210 kPa set at 25 degC)
    heat_W: float               # the tyre model's loss at ISO conditions (s = 1)


def _warmup(params: ThermalParams, heat_W: float, temp_ref_K: float, pressure_ref_Pa: float,
            ambient_K: float, pressure_exponent: float, duration_s: float, rate_hz: float,
            set_temp_K: float | None = None):
    """Constant ISO speed and load from a soak at ``ambient_K``, 210 kPa set at
    ``set_temp_K`` (default the ambient): (tyre, gas, wheel) temperatures, the pressure and
    the multiplier at the end of ``duration_s`` (the steps of :class:`WheelThermal`)."""
    cond = ThermalConditions(ambient_c=ambient_K - ZERO_C_K, rate_hz=rate_hz,
                             tyre_start_c=None if set_temp_K is None else set_temp_K - ZERO_C_K)
    st = WheelThermal(1, cond, heat_W, pressure_exponent, params,
                      reference=IsoReference(temp_ref_K, 0.0, 0.0, pressure_ref_Pa, heat_W))
    n = max(1, int(round(duration_s * rate_hz)))
    dt = duration_s / n
    for _ in range(n):
        st.update(dt, [st.scale[0] * heat_W * dt], [ISO_SPEED_MPS], [ISO_LOAD_N])
    return ((st.tread_temp_K(0), st.gas_temp_K(0), st.wheel_temp_K(0)), st.pressure_Pa(0),
            st.state_scale(0))


@functools.lru_cache(maxsize=64)
def iso_reference(params: ThermalParams, heat_W: float, pressure_exponent: float,
                  rate_hz: float = DEFAULT_RATE_HZ) -> IsoReference:
    """The calibration point: the state after the ISO 28580 warm-up of a C1 tyre.

    30 min at 80 km/h and 80 % of the load-index load, 210 kPa set at the 25 degC ambient
    and capped, starting from a soak at 25 degC. The multiplier of the warm-up depends on
    T_ref and p_ref themselves, so (T_ref, p_ref) is the fixed point where the model ends the
    warm-up at them (then s = 1: the ISO test returns the tyre model's ISO coefficient).
    ``heat_W`` is the tyre model's loss at ISO conditions (RRC_iso Fz V).
    """
    amb = ISO_AMBIENT_C + ZERO_C_K
    t_ref, p_ref = amb + 30.0, ISO_PRESSURE_PA * 1.1
    for _ in range(60):
        (tt, tg, tw), p, _ = _warmup(params, heat_W, t_ref, p_ref, amb, pressure_exponent,
                                     ISO_WARMUP_S, rate_hz)
        done = abs(tt - t_ref) < 1e-9 and abs(p - p_ref) < 1e-6
        # the map is a contraction (the feedback a Q / G ~ 0.3 < 1): plain iteration
        t_ref, p_ref = tt, p
        if done:
            return IsoReference(tt, tg, tw, p, float(heat_W))
    raise RuntimeError("thermal calibration (ISO 28580 warm-up) did not converge")


def iso_rr_after_warmup(params: ThermalParams, ref: IsoReference, ambient_c: float,
                        pressure_exponent: float, rate_hz: float = DEFAULT_RATE_HZ) -> float:
    """The multiplier s the ISO test (30 min, 210 kPa set at the ambient, capped) measures
    at another ambient temperature: RR(t_amb) / RR(25 degC)."""
    _, _, s = _warmup(params, ref.heat_W, ref.tyre_temp_K, ref.pressure_Pa,
                      ambient_c + ZERO_C_K, pressure_exponent, ISO_WARMUP_S, rate_hz)
    return s


def model_kt(params: ThermalParams, heat_W: float, pressure_exponent: float,
             ambient_c: float = ISO_AMBIENT_C, delta_K: float = 1.0,
             rate_hz: float = DEFAULT_RATE_HZ) -> float:
    """The model's own ISO 28580 ambient coefficient, -(1/RR) dRR/dt_amb [1/K], by a central
    difference of :func:`iso_rr_after_warmup` (the standard's Kt = 0.008 /K for C1)."""
    ref = iso_reference(params, heat_W, pressure_exponent, rate_hz)
    hi = iso_rr_after_warmup(params, ref, ambient_c + delta_K, pressure_exponent, rate_hz)
    lo = iso_rr_after_warmup(params, ref, ambient_c - delta_K, pressure_exponent, rate_hz)
    mid = iso_rr_after_warmup(params, ref, ambient_c, pressure_exponent, rate_hz)
    return -(hi - lo) / (2.0 * delta_K * mid)


def calibrate_sensitivity(params: ThermalParams | None = None, heat_W: float | None = None,
                          pressure_exponent: float = -0.4, kt: float = ISO_KT_PER_K) -> float:
    """The tyre-temperature sensitivity a [1/K] for which the model reproduces ISO 28580's
    Kt at 25 degC (secant on a). Default heat: the EBM's ISO loss (0.0090 x 7259 N x
    22.2 m/s)."""
    params = params or ThermalParams()
    if heat_W is None:
        heat_W = 0.0090 * ISO_LOAD_N * ISO_SPEED_MPS

    def err(a):
        return model_kt(replace(params, rr_sensitivity_per_K=a), heat_W, pressure_exponent) - kt

    a0, a1 = kt, 1.5 * kt
    e0, e1 = err(a0), err(a1)
    for _ in range(30):
        a2 = a1 - e1 * (a1 - a0) / (e1 - e0)
        a0, e0, a1, e1 = a1, e1, a2, err(a2)
        if abs(e1) < 1e-9:
            break
    return float(a1)


# ---------------------------------------------------------------------------------------
# Conditions of a run
# ---------------------------------------------------------------------------------------

THERMAL_MODES = ("cold", "warm", "off")
AMBIENT_RANGE_C = (-40.0, 50.0)
TYRE_START_RANGE_C = (-40.0, 90.0)


@dataclass(frozen=True)
class ThermalConditions:
    """How a run treats tyre temperature and pressure.

    mode : ``"cold"`` (start soaked at ``tyre_start_c``, default the ambient), ``"warm"``
        (start in the state after the ISO 28580 warm-up: today's behaviour at the start),
        ``"off"`` (no thermal model: the tyre model's operating condition throughout, the
        paper's assumption).
    ambient_c : ambient (air and road) temperature [degC]; None: the cycle's regulatory test
        temperature (:func:`mjroll.cycles.regulatory_temperature_c`).
    tyre_start_c : cold start only, the soaked tyre's temperature [degC] (None: ambient).
    set_pressure_kPa : the cold inflation pressure, set at the tyre's start temperature
        (gauge) [kPa]; warm start: the ISO state's gas.
    rate_hz : rate of the thermal integration [Hz].
    """

    mode: str = "cold"
    ambient_c: float | None = None
    tyre_start_c: float | None = None
    set_pressure_kPa: float = ISO_PRESSURE_PA / 1e3
    rate_hz: float = DEFAULT_RATE_HZ

    def __post_init__(self):
        mode = str(self.mode).lower()
        object.__setattr__(self, "mode", mode)
        if mode not in THERMAL_MODES:
            raise InputError(f"unknown thermal mode {self.mode!r} (choose from "
                             f"{', '.join(THERMAL_MODES)})", source="--thermal")
        _check_range(self.ambient_c, AMBIENT_RANGE_C, "--ambient-c")
        _check_range(self.tyre_start_c, TYRE_START_RANGE_C, "--tyre-start-c")
        if self.tyre_start_c is not None and mode != "cold":
            raise InputError("a tyre start temperature needs a cold start (not with "
                             "--warm-start or --thermal off)", source="--tyre-start-c")
        if mode == "off" and self.ambient_c is not None:
            raise InputError("the ambient temperature has no effect with --thermal off",
                             source="--ambient-c")
        for name, lo, hi in (("set_pressure_kPa", 50.0, 600.0), ("rate_hz", 0.01, 1000.0)):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and lo <= v <= hi):
                raise InputError(f"must be in {lo:g}..{hi:g}, got {v!r}",
                                 source=f"thermal.{name}")

    @classmethod
    def coerce(cls, value) -> ThermalConditions:
        """None -> the default (cold start at the regulatory ambient); a mode string; a dict
        of fields; a ThermalConditions."""
        if value is None:
            return cls()
        if isinstance(value, cls):
            return value
        if isinstance(value, str):
            return cls(mode=value)
        if isinstance(value, dict):
            unknown = set(value) - {f for f in cls.__dataclass_fields__}
            if unknown:
                raise InputError(f"unknown thermal setting(s) {sorted(unknown)}",
                                 source="thermal")
            return cls(**value)
        raise InputError(f"cannot read thermal conditions from {value!r}", source="thermal")

    @property
    def enabled(self) -> bool:
        return self.mode != "off"

    def resolved(self, cycle_name: str | None = None) -> ThermalConditions:
        """A copy with the ambient filled in (the cycle's regulatory temperature)."""
        if not self.enabled or self.ambient_c is not None:
            return self
        from mjroll.cycles import regulatory_temperature_c

        return replace(self, ambient_c=regulatory_temperature_c(cycle_name))

    def to_dict(self) -> dict:
        return asdict(self)


@functools.lru_cache(maxsize=64)
def counterfactual(conditions: ThermalConditions) -> ThermalConditions:
    """The other start of a run's conditions (cold <-> warm, from the soak at the ambient):
    its counterfactual (kept: the conditions' validation costs tens of microseconds)."""
    return replace(conditions, mode="warm" if conditions.mode == "cold" else "cold",
                   tyre_start_c=None)


def _check_range(value, bounds, source):
    if value is None:
        return
    if not (isinstance(value, (int, float)) and math.isfinite(value)
            and bounds[0] <= value <= bounds[1]):
        raise InputError(f"{value!r} degC is outside {bounds[0]:g}..{bounds[1]:g} degC",
                         source=source)


# ---------------------------------------------------------------------------------------
# The state of a vehicle's tyres
# ---------------------------------------------------------------------------------------

class WheelThermal:
    """Temperatures, pressures and rolling-resistance multipliers of ``n`` wheels.

    ``update(dt_s, heat_J, speed_mps, fz_N)`` advances every wheel by one trapezoidal step
    with the heat each wheel's tyre dissipated since the last update and returns the
    multipliers for the next interval (a list of floats; the multiplier at the interval's
    midpoint, the state extrapolated from the last two). Plain floats (it runs inside
    simulation loops). Energy bookkeeping per wheel: ``heat_in_J``, ``stored_J()``,
    ``rejected_J`` (and its parts ``to_air_J``, ``to_road_J``).

    Parameters
    ----------
    n : number of wheels; conditions : :class:`ThermalConditions` (resolved: ambient set);
    iso_heat_W : the tyre model's loss at ISO 28580 conditions [W];
    pressure_exponent : the tyre model's beta in F_rr ~ p^beta;
    params : :class:`ThermalParams`; reference : the calibration point (default
    :func:`iso_reference` of these parameters and heat).
    """

    def __init__(self, n: int, conditions: ThermalConditions, iso_heat_W: float,
                 pressure_exponent: float, params: ThermalParams | None = None,
                 reference: IsoReference | None = None):
        self.params = params or DEFAULT_PARAMS
        self.params.validate()
        if not conditions.enabled:
            raise ValueError("WheelThermal needs an enabled thermal mode")
        if conditions.ambient_c is None:
            raise ValueError("resolve the ambient temperature first (conditions.resolved)")
        self.conditions = conditions
        self.n = int(n)
        self.beta_p = float(pressure_exponent)
        self.ref = reference or iso_reference(self.params, float(iso_heat_W), self.beta_p,
                                              float(conditions.rate_hz))
        self.ambient_K = conditions.ambient_c + ZERO_C_K
        amb = self.ambient_K
        p = self.params
        g_tc, g_sc, g_tg, g_gw, wheel_ha = p.fixed_conductances()
        self._fixed = (g_tc, g_sc, g_tg * g_gw / (g_tg + g_gw), wheel_ha)
        self.r_t, self.r_w = g_tg / (g_tg + g_gw), g_gw / (g_tg + g_gw)
        if conditions.mode == "warm":
            start = (self.ref.tyre_temp_K, self.ref.wheel_temp_K)
            # the ISO test's gas: 210 kPa set at 25 degC
            self.set_pressure_Pa = ISO_PRESSURE_PA
            self.set_temp_K = ISO_AMBIENT_C + ZERO_C_K
        else:
            t0 = amb if conditions.tyre_start_c is None else conditions.tyre_start_c + ZERO_C_K
            start = (t0, t0)
            self.set_pressure_Pa = conditions.set_pressure_kPa * 1e3
            self.set_temp_K = t0
        self.c_t = p.tyre_heat_capacity_J_per_K
        self.c_w = p.wheel_heat_capacity_J_per_K
        self._beta_h = p.convection_beta
        self._e_pair = p.effusivity_pair
        self._p_abs_per_K = (self.set_pressure_Pa + P_ATM_PA) / self.set_temp_K
        self.th_t = [start[0] - amb] * self.n
        self.th_w = [start[1] - amb] * self.n
        self._prev = [(start[0] - amb, start[1] - amb)] * self.n
        self._th0 = (start[0] - amb, start[1] - amb)
        self.heat_in_J = [0.0] * self.n
        self.rejected_J = [0.0] * self.n
        self.to_air_J = [0.0] * self.n
        self.to_road_J = [0.0] * self.n
        self.scale = [self.state_scale(i) for i in range(self.n)]
        self.time_s = 0.0

    # -- the multiplier and the pressure -------------------------------------------------
    @property
    def th_g(self) -> list[float]:
        return [self.r_t * t + self.r_w * w for t, w in zip(self.th_t, self.th_w)]

    def _pressure(self, th_g: float) -> float:
        return self._p_abs_per_K * (self.ambient_K + th_g) - P_ATM_PA

    def _factors(self, th_t: float, th_w: float) -> tuple[float, float]:
        f_t = math.exp(-self.params.rr_sensitivity_per_K
                       * (self.ambient_K + th_t - self.ref.tyre_temp_K))
        p = self._pressure(self.r_t * th_t + self.r_w * th_w)
        return f_t, (p / self.ref.pressure_Pa) ** self.beta_p if p > 0.0 else 1.0

    def pressure_Pa(self, i: int) -> float:
        return self._pressure(self.r_t * self.th_t[i] + self.r_w * self.th_w[i])

    def factors(self, i: int) -> tuple[float, float]:
        """(temperature factor, pressure factor) of the multiplier in force (the midpoint
        state of the current interval)."""
        t, w = self._midpoint(i)
        return self._factors(t, w)

    def state_scale(self, i: int) -> float:
        """The multiplier of the present state (not extrapolated)."""
        f_t, f_p = self._factors(self.th_t[i], self.th_w[i])
        return f_t * f_p

    def _midpoint(self, i: int) -> tuple[float, float]:
        t, w = self.th_t[i], self.th_w[i]
        t0, w0 = self._prev[i]
        return t + 0.5 * (t - t0), w + 0.5 * (w - w0)

    def tread_temp_K(self, i: int) -> float:
        return self.ambient_K + self.th_t[i]

    def gas_temp_K(self, i: int) -> float:
        return self.ambient_K + self.r_t * self.th_t[i] + self.r_w * self.th_w[i]

    def wheel_temp_K(self, i: int) -> float:
        return self.ambient_K + self.th_w[i]

    def stored_J(self, i: int) -> float:
        """Heat stored in the tyre and the wheel since the start [J]."""
        t0, w0 = self._th0
        return self.c_t * (self.th_t[i] - t0) + self.c_w * (self.th_w[i] - w0)

    # -- one step ------------------------------------------------------------------------
    def update(self, dt_s: float, heat_J, speed_mps, fz_N) -> list[float]:
        """Advance by ``dt_s`` with per-wheel heat input ``heat_J`` [J] (what the tyre
        dissipated since the last update), speed [m/s] and load [N] (sequences of n);
        return the new multipliers (also in :attr:`scale`)."""
        if not dt_s > 0.0:
            return self.scale
        p = self.params
        g_tc, g_sc, g_tw, wheel_ha = self._fixed
        h0, beta, q = p.h0_W_per_m2K, self._beta_h, p.convection_exponent
        a_tr, a_sd = p.tread_area_m2, p.side_area_m2
        a_ref, fz_ref = p.contact_half_length_ref_m, p.contact_load_ref_N
        # road, road_contact_conductance: 2a w f 2 e* sqrt(V / (2 pi a)) = 4 w f e* sqrt(a V / 2 pi)
        road_k = 4.0 * TREAD_WIDTH_M * p.tread_net_fraction * self._e_pair / math.sqrt(2.0 * math.pi)
        kt, kw = self.c_t / dt_s, self.c_w / dt_s
        hh = 0.5 * g_tw
        for i in range(self.n):
            v = abs(float(speed_mps[i]))
            fz = float(fz_N[i])
            hq = float(heat_J[i])
            h = h0 + beta * v ** q
            a = a_ref * (fz / fz_ref) ** (1.0 / 3.0) if fz > 0.0 else 0.0
            g_rd = road_k * math.sqrt(a * v)
            g_ta = h * a_tr
            g_surf = g_ta + g_rd
            g_tread = g_tc * g_surf / (g_tc + g_surf)
            g_sa = h * a_sd
            g_out = g_tread + g_sc * g_sa / (g_sc + g_sa)
            g_wa = h * wheel_ha
            # trapezoidal step (step_trapezoidal, inlined)
            t0, w0 = self.th_t[i], self.th_w[i]
            a11 = kt + 0.5 * g_out + hh
            a22 = kw + hh + 0.5 * g_wa
            b1 = (kt - 0.5 * g_out - hh) * t0 + hh * w0 + hq / dt_s
            b2 = hh * t0 + (kw - hh - 0.5 * g_wa) * w0
            det = a11 * a22 - hh * hh
            t = (b1 * a22 + hh * b2) / det
            w = (a11 * b2 + hh * b1) / det
            self._prev[i] = (t0, w0)
            self.th_t[i], self.th_w[i] = t, w
            tm, wm = 0.5 * (t0 + t), 0.5 * (w0 + w)
            self.heat_in_J[i] += hq
            self.rejected_J[i] += dt_s * (g_out * tm + g_wa * wm)
            surf = g_tread * tm / g_surf if g_surf > 0.0 else 0.0   # tread surface, above ambient
            self.to_road_J[i] += dt_s * g_rd * surf
            self.to_air_J[i] += dt_s * (g_out * tm - g_rd * surf + g_wa * wm)
            f_t, f_p = self._factors(*self._midpoint(i))
            self.scale[i] = f_t * f_p
        self.time_s += dt_s
        return self.scale

    def state(self, i: int) -> dict:
        """One wheel's state for output: temperatures [degC], pressure [kPa], factors."""
        f_t, f_p = self.factors(i)
        return {"tread_temp_degC": self.tread_temp_K(i) - ZERO_C_K,
                "gas_temp_degC": self.gas_temp_K(i) - ZERO_C_K,
                "wheel_temp_degC": self.wheel_temp_K(i) - ZERO_C_K,
                "inflation_pressure_kPa": self.pressure_Pa(i) / 1e3,
                "rr_scale": self.scale[i], "rr_temperature_factor": f_t,
                "rr_pressure_factor": f_p}


# ---------------------------------------------------------------------------------------
# A whole series at once (half-car; the counterfactual runs of a multibody run)
# ---------------------------------------------------------------------------------------

class ThermalSeries:
    """What :func:`integrate` returns. Per wheel (rows), over the input grid (arrays made on
    first use from the per-step results): ``scale`` (multiplier on the rolling part, held
    on each thermal step), ``temperature_factor``, ``pressure_factor``, ``tread_temp_K``,
    ``gas_temp_K``, ``wheel_temp_K``, ``pressure_Pa`` (linear between the steps),
    ``segment_scale`` (the multiplier of each grid segment), :meth:`cumulative_loss_J` (the
    loss from the start, summed over the wheels; :func:`cumulative_loss_J` for several
    series at once); and per wheel ``loss_J`` (the
    thermal model's heat input = the loss), ``loss_rolling_base_J`` (the rolling part at
    s = 1), ``extra_temperature_J`` / ``extra_pressure_J`` (the loss beyond s = 1 by cause,
    a log split of s = f_T f_p), ``heat_stored_J``, ``heat_rejected_J``, ``heat_to_road_J``
    (None for a counterfactual integrated with ``full=False``).
    """

    def __init__(self, grid: _Grid, chain: dict):
        self._grid = grid
        self._s_k, self._ln_ft = chain["s_k"], chain["ln_ft"]
        self._tt, self._tw = chain["tt"], chain["tw"]      # at the step boundaries
        self._amb, self._r = chain["ambient_K"], (chain["r_t"], chain["r_w"])
        self._p_g0, self._p_slope = chain["p_g0"], chain["p_slope"]
        rows = slice(None) if grid.identity else grid.rows
        self.loss_J, self.loss_rolling_base_J = chain["loss"][rows], grid.base[rows]
        self.extra_temperature_J = chain["extra_t"][rows]
        self.extra_pressure_J = chain["extra_p"][rows]
        full = "stored" in chain
        self.heat_stored_J = chain["stored"][rows] if full else None
        self.heat_rejected_J = chain["rejected"][rows] if full else None
        self.heat_to_road_J = chain["to_road"][rows] if full else None
        self._cache: dict = {}

    def _rows(self, x):
        """Distinct wheels -> the input's rows (no copy when they are the same)."""
        rows = self._grid.rows
        return x if self._grid.identity else x[rows]

    def _interp(self, values):
        return self._grid.interp(values)

    def _held(self, x):
        return self._grid.held(x)

    def _gas(self, tt, tw):
        r_t, r_w = self._r
        return r_t * tt + r_w * tw

    @property
    def scale(self):
        if "scale" not in self._cache:
            self._cache["scale"] = self._rows(self._held(self._s_k))
        return self._cache["scale"]

    @property
    def tread_temp_K(self):
        return self._rows(self._interp(self._amb + self._tt))

    @property
    def wheel_temp_K(self):
        return self._rows(self._interp(self._amb + self._tw))

    @property
    def gas_temp_K(self):
        return self._rows(self._interp(self._amb + self._gas(self._tt, self._tw)))

    @property
    def pressure_Pa(self):
        # linear in the gas temperature (constant volume)
        return self._rows(self._interp(self._p_g0 + self._p_slope
                                       * self._gas(self._tt, self._tw)))

    @property
    def temperature_factor(self):
        return self._rows(self._held(np.exp(self._ln_ft)))

    @property
    def pressure_factor(self):
        return self._rows(self._held(self._s_k / np.exp(self._ln_ft)))

    @property
    def segment_scale(self):
        if "seg" not in self._cache:
            self._cache["seg"] = self._rows(np.repeat(self._s_k, self._grid.n_seg, axis=1))
        return self._cache["seg"]

    def cumulative_loss_J(self, index, weights=None, scaled: bool = True) -> np.ndarray:
        """:func:`cumulative_loss_J` of this series alone."""
        return cumulative_loss_J(index, {"": (self, scaled)}, weights)[""]

    def columns(self, rows=None, wheels=WHEEL_NAMES) -> dict:
        """The time-series columns of :func:`series_columns` (``rows[i]``: the input row of
        wheel i): views of one array per quantity and distinct wheel."""
        rows = list(range(len(wheels))) if rows is None else rows
        m = self._tt.shape[0]
        c = self._amb - ZERO_C_K
        # tread and gas [degC] and the pressure [kPa] (constant volume: linear in the gas
        # temperature) at the step boundaries, then all at once onto the grid (linear in
        # time between the boundaries, as the states are)
        vals = np.empty((3 * m, self._tt.shape[1]))
        tread, gas, press = vals[:m], vals[m:2 * m], vals[2 * m:]
        np.add(self._tt, c, out=tread)
        r_t, r_w = self._r
        np.multiply(self._tt, r_t, out=gas)
        gas += self._tw * r_w
        np.multiply(gas, self._p_slope / 1e3, out=press)
        press += self._p_g0 / 1e3
        gas += c
        lin = self._interp(vals)
        scale = self.scale if self._grid.identity else self._held(self._s_k)
        out = {}
        for w, r in zip(wheels, rows):
            d = self._grid.rows[r]
            out[f"tread_temp_{w}_degC"] = lin[d]
            out[f"gas_temp_{w}_degC"] = lin[m + d]
            out[f"inflation_pressure_{w}_kPa"] = lin[2 * m + d]
            out[f"rr_scale_{w}"] = scale[d]
        return out

    # the state at the end and the peak, without the grid (per wheel)
    def tread_temp_end_K(self):
        return self._amb + self._tt[self._grid.rows, -1]

    def tread_temp_max_K(self):
        return self._amb + float(np.max(self._tt))

    def pressure_end_Pa(self):
        r_t, r_w = self._r
        rows = self._grid.rows
        return self._p_g0 + self._p_slope * (r_t * self._tt[rows, -1] + r_w * self._tw[rows, -1])

    def end_state(self) -> tuple[list, float, list]:
        """Per input row: the tread temperature at the end [K], its peak over every row [K]
        and the pressure at the end [Pa], as floats (what :func:`state_summary` reports)."""
        r_t, r_w = self._r
        amb, p0, ps = self._amb, self._p_g0, self._p_slope
        tt = self._tt[:, -1].tolist()
        tw = self._tw[:, -1].tolist()
        rows = self._grid.rows
        return ([amb + tt[d] for d in rows], amb + float(self._tt.max()),
                [p0 + ps * (r_t * tt[d] + r_w * tw[d]) for d in rows])


class _Grid:
    """A grid's thermal intervals and the operations on them that :func:`integrate_modes`
    needs: the interval sums of the segments' trapezoids (:meth:`sums`), an interval
    quantity held on the grid (:meth:`held`) or linear between the step boundaries
    (:meth:`interp`). At a half-car's size (2 x 18 741 samples on FTP-75) an array pass
    costs about 10 us and a call a few, so each is a few passes over all its rows at once
    (np.repeat expands an interval quantity in one pass, ten times faster than an index
    array's gather). On a regular grid (every interval but the last of L segments: the
    built-in cycles at the default rates) the interval sums are those of the rows of a
    reshaped view (einsum: one pass instead of a product and a reduceat)."""

    def __init__(self, t: np.ndarray, rate: float):
        n = t.size
        self.t = t
        self.hdt = hdt = t[1:] - t[:-1]
        hdt *= 0.5          # (a + b) (dt / 2) rounds as 0.5 (a + b) dt: the trapezoids
        kf = t[:-1] - t[0]
        kf *= rate
        kf += 1e-9
        np.floor(kf, out=kf)
        starts = np.flatnonzero(kf[1:] != kf[:-1])
        starts += 1
        self.starts = starts = np.concatenate(([0], starts))
        self.nk = nk = starts.size
        # the segments of each interval, and its grid samples (the last sample: the last's)
        self.n_seg = np.diff(np.append(starts, n - 1))
        self.n_grid = self.n_seg.copy()
        self.n_grid[-1] += 1
        self.step_times = np.append(t[starts], t[-1])
        # each sample's time since its step's start (for interp)
        self.dt_b = t - np.repeat(self.step_times[:-1], self.n_grid)
        # node weights of the trapezoids: sum_j (x_j + x_j+1) dt_j / 2 = sum_j x_j w_j, with
        # w_j = (dt_j-1 + dt_j) / 2; an interval's sum is that of x w over its nodes, less
        # the half-segment its first node owes the interval before, plus the one the next
        # interval's first node owes it
        self.w = w = np.empty(n)
        w[:-1] = hdt
        w[-1] = 0.0
        w[1:] += hdt
        self.w_in = hdt[starts[1:] - 1]
        dur = np.add.reduceat(hdt, starts)
        dur *= 2.0
        self.dur = dur
        self.idt = 1.0 / dur
        self.plans: dict = {}           # cumulative_loss_J's, per set of samples
        self.inv_step = 1.0 / np.diff(self.step_times)
        L = int(self.n_seg[0])
        self.regular = nk >= 2 and bool(np.all(self.n_seg[:-1] == L))
        if self.regular:
            self.L, self.R = L, R = L, (nk - 1) * L    # the blocks, and the last's start
            # each regular interval's own node weights (its first node: the half-segment
            # after it only; the one before belongs to the interval before), the next
            # interval's first node's half-segment (w_in), and the last interval's nodes
            self.w3 = w3 = w[:R].reshape(nk - 1, L).copy()
            w3[:, 0] = hdt[starts[:-1]]
            self.w_last = w[R:].copy()
            self.w_last[0] = hdt[R]
            self.dtb3 = d3 = self.dt_b[:R].reshape(nk - 1, L)
            # where every block's sample times from its start are the same (an evenly
            # sampled grid: to the times' round-off), interp is the product of the
            # (value, slope) pairs with one (1, t - t_b) basis: a matrix product, four
            # times faster than a broadcast over the blocks' short rows
            tol = 16.0 * np.finfo(float).eps * max(1.0, float(np.max(np.abs(t))))
            self.lerp = (np.vstack([np.ones(L), d3[0]])
                         if float(np.max(np.abs(d3 - d3[0]))) <= tol else None)

    def sums(self, *xs: np.ndarray) -> np.ndarray:
        """(rows, N) samples, one array or several -> (all their rows, intervals) sums of
        their segments' trapezoids (the arrays' rows stacked in order)."""
        nk = self.nk
        sizes = [x.shape[0] for x in xs]
        out = np.empty((sum(sizes), nk))
        r0 = 0
        if self.regular:
            R, L = self.R, self.L
            b = np.empty((out.shape[0], nk - 1))
            for x, r in zip(xs, sizes):
                o = out[r0:r0 + r]
                np.einsum("mql,ql->mq", x[:, :R].reshape(r, nk - 1, L), self.w3,
                          out=o[:, :-1])
                o[:, -1] = x[:, R:] @ self.w_last
                np.multiply(x[:, L:R + 1:L], self.w_in, out=b[r0:r0 + r])
                r0 += r
            out[:, :-1] += b
            return out
        for x, r in zip(xs, sizes):
            o = out[r0:r0 + r]
            o[:] = np.add.reduceat(x * self.w, self.starts, axis=1)
            b = x[:, self.starts[1:]] * self.w_in
            o[:, 1:] -= b
            o[:, :-1] += b
            r0 += r
        return out

    def held(self, x: np.ndarray) -> np.ndarray:
        """(rows, intervals) -> (rows, N), held on each interval (the last sample: the
        last interval's)."""
        return np.repeat(x, self.n_grid, axis=1)

    def held_times(self, k: np.ndarray, x: np.ndarray) -> np.ndarray:
        """(rows, intervals) held on the grid, times (1 or rows, N) samples -> (rows, N)
        (on a regular grid in one pass, by broadcasting over the blocks)."""
        if not self.regular:
            out = self.held(k)
            out *= x
            return out
        rows, nk, R, L = k.shape[0], self.nk, self.R, self.L
        out = np.empty((rows, self.t.size))
        np.multiply(k[:, :-1, None], x[:, :R].reshape(x.shape[0], nk - 1, L),
                    out=out[:, :R].reshape(rows, nk - 1, L))
        np.multiply(k[:, -1:], x[:, R:], out=out[:, R:])
        return out

    def interp(self, values: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
        """(rows, intervals + 1) values at the step boundaries -> (rows, N), linear in time
        between them: numpy.interp's formula, slope (t - t_b) + v_b, and the last value at
        the last sample (into ``out`` if given)."""
        slope = values[:, 1:] - values[:, :-1]
        slope *= self.inv_step
        if out is None:
            out = np.empty((values.shape[0], self.t.size))
        if self.regular:
            rows, nk, R, L = values.shape[0], self.nk, self.R, self.L
            o3 = out[:, :R].reshape(rows, nk - 1, L)
            if self.lerp is not None:
                a = np.empty((rows, nk - 1, 2))
                a[:, :, 0] = values[:, :nk - 1]
                a[:, :, 1] = slope[:, :-1]
                np.matmul(a, self.lerp, out=o3)
            else:
                np.multiply(slope[:, :-1, None], self.dtb3, out=o3)
                o3 += values[:, :nk - 1, None]
            tail = out[:, R:]
            np.multiply(slope[:, -1:], self.dt_b[R:], out=tail)
            tail += values[:, nk - 1:nk]
        else:
            np.multiply(np.repeat(slope, self.n_grid, axis=1), self.dt_b, out=out)
            out += np.repeat(values[:, :-1], self.n_grid, axis=1)
        out[:, -1] = values[:, -1]
        return out


_GRIDS: dict = {}
_GRIDS_KEPT = 8


def _same_trace(a, b) -> bool:
    """Two ``trace`` keys (see :func:`integrate_modes`) are equal (None: unknown)."""
    return (a is not None and b is not None and len(a) == len(b)
            and all(np.array_equal(x, y) for x, y in zip(a, b)))


def _grid_of(t: np.ndarray, rate: float, trace=None) -> _Grid:
    """The :class:`_Grid` of the grid ``t`` at ``rate``, kept for the next runs on the same
    grid (a sweep's, the half-car runs of one cycle): its intervals depend on nothing else.
    Found by the grid's content (an equality test costs a tenth of building it), or by the
    trace the grid was made from (``trace``: smaller). Returns (grid, whether ``t`` is the
    grid of its trace)."""
    key = (t.size, float(t[0]), float(t[-1]), float(rate))
    got = _GRIDS.get(key)
    if got is not None:
        if _same_trace(got.trace, trace):
            return got, True
        if np.array_equal(got.t, t):
            return got, False
    got = _Grid(t.copy(), rate)
    got.trace = None if trace is None else tuple(np.array(x, copy=True) for x in trace)
    if len(_GRIDS) >= _GRIDS_KEPT:
        _GRIDS.pop(next(iter(_GRIDS)), None)
    _GRIDS[key] = got
    return got, trace is not None


def thermal_intervals(time_s: np.ndarray, rate_hz: float) -> np.ndarray:
    """Index of the thermal interval of each grid segment [t_i, t_i+1] (floor of the start
    time in thermal periods, renumbered from 0 without gaps)."""
    t = np.asarray(time_s, float)
    k = np.floor((t[:-1] - t[0]) * rate_hz + 1e-9)
    return np.concatenate(([0], np.cumsum(k[1:] != k[:-1]))).astype(np.int64)


class _SpeedPart:
    """What the thermal steps need of a speed trace on a grid, independent of the loads and
    the losses: the interval means of |V|^q and sqrt|V| and of the sidewall conductance
    G_side (per speed row), what follows from them (h A_tread and G_wa per interval), and
    the grid values that the tread conductance combines with the road's (sqrt|V|, and
    h A_tread + G_tc)."""

    def __init__(self, g: _Grid, sp: np.ndarray, prm: ThermalParams):
        mv, n = sp.shape
        self.sp = sp
        g_tc, g_sc, _, _, wheel_ha = prm.fixed_conductances()
        x = np.empty((3 * mv, n))
        vq, vs, side = x[:mv], x[mv:2 * mv], x[2 * mv:]
        np.power(sp, prm.convection_exponent, out=vq)
        np.sqrt(sp, out=vs)
        h = vq * prm.convection_beta
        h += prm.h0_W_per_m2K
        g_sa = h * prm.side_area_m2
        np.multiply(g_sa, g_sc, out=side)
        g_sa += g_sc
        side /= g_sa                              # G_side = G_sc h A_s / (G_sc + h A_s)
        h *= prm.tread_area_m2
        h += g_tc
        self.vs, self.h_at_tc = vs, h             # sqrt|V|, h A_tread + G_tc on the grid
        k = g.sums(x)
        k *= g.idt
        self.vq_k, self.vs_k, self.side_k = k[:mv], k[mv:2 * mv], k[2 * mv:]
        self.side_tc_k = self.side_k + g_tc
        h_k = prm.h0_W_per_m2K + prm.convection_beta * self.vq_k
        self.ta_tc_k = h_k * prm.tread_area_m2 + g_tc
        self.g_wa_k = h_k * wheel_ha
        self.wa_dur_k = self.g_wa_k * g.dur


_SPEEDS: dict = {}


def _speed_part(g: _Grid, sp: np.ndarray, prm: ThermalParams, by_trace=False) -> _SpeedPart:
    """The :class:`_SpeedPart` of ``sp`` on ``g``, kept for the next runs on the same trace
    (the half-car follows its cycle's speed trace exactly: every run of a cycle, a sweep's
    alignments and vehicles, shares it). Found by content, as :func:`_grid_of`, or, where
    ``by_trace`` (the grid is its trace's: :func:`_grid_of`) and the kept part was made so
    too, by the grid's trace: the speed is a function of it."""
    key = (id(g), id(prm), sp.shape)
    got = _SPEEDS.get(key)
    if (got is not None and got.grid is g and got.prm is prm
            and ((by_trace and got.by_trace) or np.array_equal(got.part.sp, sp))):
        return got.part
    part = _SpeedPart(g, sp.copy(), prm)
    if len(_SPEEDS) >= _GRIDS_KEPT:
        _SPEEDS.pop(next(iter(_SPEEDS)), None)
    # the grid and the parameters are kept alive with the entry, so their ids stay theirs
    _SPEEDS[key] = SimpleNamespace(grid=g, prm=prm, part=part, by_trace=by_trace)
    return part


class _LoadPart:
    """What the thermal steps need of the wheels' interval-mean loads on a speed trace
    (:class:`_SpeedPart`), independent of the losses and the starts: the road's
    conductance coefficient, the interval-mean G_out, the steps' 2 x 2 maps M and the
    coefficients that take an interval's heat [J] to the new states, and the energy
    bookkeeping's coefficients (rejected, to the road)."""

    def __init__(self, g: _Grid, v: _SpeedPart, fz_k: np.ndarray, prm: ThermalParams):
        self.fz_k = fz_k                          # interval-mean loads (m, n_k): the key
        m, nk = fz_k.shape
        g_tc, _, g_tg, g_gw, _ = prm.fixed_conductances()
        # interval-mean conductances: the trapezoid of their grid values (they enter the
        # balance linearly, G theta; the means of V^q and sqrt(V) alone, put through the
        # series formulas, move an FTP-75 loss by 3e-4 at 0.25 Hz: launches from standstill).
        # Only the series combinations G_tread and G_side need the grid: the wheel's and
        # the road's conductances are linear in V^q and sqrt(V); the load enters through
        # a(Fz)^(1/2) ~ Fz^(1/6), taken at the interval's mean load (the load changes by a
        # few per cent within an interval). The road: road_contact_conductance,
        # 4 w f e* sqrt(a V / 2 pi), with a = a_ref (Fz / Fz_ref)^(1/3)
        # (contact_half_length_m).
        road_k = np.maximum(fz_k, 0.0)
        np.power(road_k, 1.0 / 6.0, out=road_k)
        road_k *= (4.0 * TREAD_WIDTH_M * prm.tread_net_fraction * prm.effusivity_pair
                   * math.sqrt(prm.contact_half_length_ref_m / (2.0 * math.pi))
                   / prm.contact_load_ref_N ** (1.0 / 6.0))            # (m, n_k)
        # G_tread = G_tc G_surf / (G_tc + G_surf) = G_tc - G_tc^2 / (G_tc + h A_t + G_road)
        y = g.held_times(road_k, v.vs)
        y += v.h_at_tc
        np.divide(g_tc * g_tc, y, out=y)
        y = g.sums(y)
        y *= g.idt
        self.g_out = g_out = np.subtract(v.side_tc_k, y, out=y)    # G_tread + G_side
        # the steps (step_trapezoidal's system): a11 = kt + G_out/2 + hh,
        # a22 = kw + G_wa/2 + hh, b11 = kt - G_out/2 - hh = 2 kt - a11, b22 = 2 kw - a22;
        # with det = a11 a22 - hh^2: M11 = (a22 b11 + hh^2) / det = 2 kt a22 / det - 1,
        # M22 = 2 kw a11 / det - 1, M12 = 2 kw hh / det, M21 = 2 kt hh / det; an interval's
        # heat Q [J] adds Q a22 / (det dt) to th_t and Q hh / (det dt) to th_w
        c_t, c_w = prm.tyre_heat_capacity_J_per_K, prm.wheel_heat_capacity_J_per_K
        hh = 0.5 * g_tg * g_gw / (g_tg + g_gw)
        idt = g.idt
        kt, kw = c_t * idt, c_w * idt
        a11 = g_out * 0.5
        a11 += kt + hh
        a22 = v.g_wa_k * 0.5
        a22 += kw + hh                            # (1 or m, n_k): the speed's
        inv = a11 * a22
        inv -= hh * hh
        np.divide(1.0, inv, out=inv)
        maps = np.empty((m, 6, nk))
        np.multiply(inv, a22, out=maps[:, 4])
        np.multiply(maps[:, 4], 2.0 * kt, out=maps[:, 0])
        maps[:, 0] -= 1.0                         # M11
        maps[:, 4] *= idt                         # heat -> th_t^+
        inv *= 2.0 * hh                           # 2 hh / det
        np.multiply(inv, kw, out=maps[:, 1])      # M12
        np.multiply(inv, kt, out=maps[:, 2])      # M21
        np.multiply(inv, 0.5 * idt, out=maps[:, 5])   # heat -> th_w^+
        inv *= a11
        np.multiply(inv, kw / hh, out=maps[:, 3])
        maps[:, 3] -= 1.0                         # M22
        # per wheel: 6 lists over the intervals (M11, M12, M21, M22, and the heat's)
        self.maps = maps.tolist()
        # the energy bookkeeping: rejected = sum dt (G_out th_t^m + G_wa th_w^m); to the
        # road (an estimate with the interval-mean conductances: the surface temperature's
        # variation within an interval is not resolved) dt G_road G_tread th_t^m / G_surf,
        # and G_tread / G_surf = G_tc / (G_tc + G_surf)
        self.out_dur = g_out * g.dur
        g_road = road_k * v.vs_k
        r = g_road * (g_tc * g.dur)
        g_road += v.ta_tc_k
        r /= g_road
        self.road_dur = r


_LOADS: dict = {}


def _load_part(g: _Grid, v: _SpeedPart, fz_k: np.ndarray, prm: ThermalParams) -> _LoadPart:
    """The :class:`_LoadPart` of the interval-mean loads ``fz_k`` on the speed trace ``v``,
    kept for the next runs with the same loads (the half-car's loads depend on the cycle and
    the vehicle only: every run of a sweep's alignments, tyre models and ambients, and every
    repeated run, shares them). Found by content (of n_k values per wheel)."""
    key = (id(v), id(prm), fz_k.shape, float(fz_k[0, 0]), float(fz_k[-1, -1]))
    got = _LOADS.get(key)
    if got is not None and got.v is v and got.prm is prm and np.array_equal(got.part.fz_k,
                                                                            fz_k):
        return got.part
    part = _LoadPart(g, v, fz_k.copy(), prm)
    if len(_LOADS) >= _GRIDS_KEPT:
        _LOADS.pop(next(iter(_LOADS)), None)
    _LOADS[key] = SimpleNamespace(v=v, prm=prm, part=part)
    return part


def _grid_sums(t, rate, prr, poth, sp, fz, prm: ThermalParams, trace=None) -> _Grid:
    """The grid's part of :func:`integrate_modes`, shared by every start: the thermal
    intervals, the interval sums of the loss energy, the speed's and the loads' parts
    (:class:`_SpeedPart`, :class:`_LoadPart`). ``prr``, ``poth``, ``fz`` (m, N) per
    distinct wheel, ``sp`` (1 or m, N) the speed's magnitude."""
    g0, by_trace = _grid_of(t, rate, trace)
    g = object.__new__(_Grid)                     # the intervals, then this run's sums
    g.__dict__.update(g0.__dict__)
    m = prr.shape[0]
    g.prr, g.poth = prr, poth
    e = g.sums(prr, poth, fz)                     # (3 m, n_k), one call
    g.E_rr, g.E_ot, fz_k = e[:m], e[m:2 * m], e[2 * m:]
    g.E_both = e[:2 * m]
    g.base = g.E_rr.sum(axis=1)
    g.E_ot_sum = g.E_ot.sum(axis=1)
    fz_k *= g.idt
    v = g.speed = _speed_part(g0, sp, prm, by_trace)
    g.load = lp = _load_part(g0, v, fz_k, prm)
    g.g_out, g.g_wa = lp.g_out, v.g_wa_k
    return g


_LOOP_WALL_S = [0.0]        # the last _chains call's step loop [s] (wall clock)


def _chains(g: _Grid, states: list, full: list) -> list[dict]:
    """The trapezoidal steps of :class:`WheelThermal` for every start (``states``, one
    WheelThermal each, for its constants) and distinct wheel, on the interval sums of
    :func:`_grid_sums`: the multiplier of a step at its midpoint, extrapolated from the last
    two states; its heat the interval's s E_rr + E_ot; then what the step's states give
    (the loss and its split by cause; where ``full``, the heat stored, rejected, to the road).

    One step is the 2 x 2 linear map of :func:`step_trapezoidal` plus the heat, which the
    multiplier scales: theta^+ = M theta + (s E_rr + E_ot) / dt (C/dt + G/2)^-1 e_1. M and
    the heat's coefficients depend on the interval and the loads only (:class:`_LoadPart`,
    kept as lists), and the loop, the only part that cannot be vectorised (each multiplier
    depends on the last state), does about 20 float operations a step and keeps the states.
    """
    st0 = states[0]
    m, nk = g.E_rr.shape
    lp = g.load
    maps = lp.maps
    energy = g.E_both.tolist()                   # E_rr, then E_ot, per wheel
    exp = math.exp
    lt, lw, ls = array.array("d"), array.array("d"), array.array("d")
    app_t, app_w, app_s = lt.append, lw.append, ls.append
    consts = []
    t_loop = time.perf_counter()
    for st in states:
        prm = st.params
        amb = st.ambient_K
        a_s = prm.rr_sensitivity_per_K
        ln_lead = -a_s * (amb - st.ref.tyre_temp_K)          # exp(-a (T_amb - T_ref))
        lead = math.exp(ln_lead)
        p_g0 = st._p_abs_per_K * amb - P_ATM_PA                # gauge at th_g = 0
        p_ref, beta_p = st.ref.pressure_Pa, st.beta_p
        # p / p_ref = x0 + xt th_t + xw th_w (the gas law at the midpoint state)
        x0 = p_g0 / p_ref
        xt = st._p_abs_per_K * st.r_t / p_ref
        xw = st._p_abs_per_K * st.r_w / p_ref
        na = -a_s
        consts.append((ln_lead, x0, xt, xw, beta_p, p_g0))
        for i in range(m):
            th_t = pt = st.th_t[0]
            th_w = pw = st.th_w[0]              # the previous state (none yet: the same)
            app_t(th_t)                         # kept twice: the first's previous
            app_t(th_t)
            app_w(th_w)
            app_w(th_w)
            for a, b, c, d, e, f, q_rr, q_ot in zip(*maps[i], energy[i], energy[m + i]):
                # the multiplier at the step's midpoint, extrapolated (WheelThermal._midpoint)
                mt = 1.5 * th_t - 0.5 * pt
                x = x0 + xt * mt + xw * (1.5 * th_w - 0.5 * pw)
                sc = lead * exp(na * mt)
                if x > 0.0:
                    sc *= x ** beta_p
                app_s(sc)
                q = sc * q_rr + q_ot                # the interval's heat [J]
                pt, pw = th_t, th_w
                th_t = a * pt + b * pw + e * q
                th_w = c * pt + d * pw + f * q
                app_t(th_t)
                app_w(th_w)
    _LOOP_WALL_S[0] = time.perf_counter() - t_loop      # for benchmarks/bench_thermal.py
    n_mode = len(states)
    # tread, wheel; per start and wheel the states th_-1 (= th_0), th_0 .. th_nk
    X = np.frombuffer(lt + lw).reshape(2, n_mode, m, nk + 2)
    TT, TW = X[0, :, :, 1:], X[1, :, :, 1:]
    # what the steps give, every start at once (n_mode, m, n_k): the multipliers (the
    # loop's), the temperature factor's logarithm, the heat the steps took in, the split
    # of the extra loss (s - 1) P_rr by cause: ln s = ln f_T + ln f_p, each cause its
    # share of the logarithm (exact, additive)
    S = np.frombuffer(ls).reshape(n_mode, m, nk)
    ln_lead = np.array([cs[0] for cs in consts])[:, None, None]
    LN_FT = X[0, :, :, 1:-1] * -1.5               # ln f_T = ln_lead - a th_t^mid
    LN_FT += 0.5 * X[0, :, :, :-2]
    LN_FT *= st0.params.rr_sensitivity_per_K
    LN_FT += ln_lead
    ln_s = np.log(S)
    share_t = np.full(S.shape, 0.5)
    np.divide(LN_FT, ln_s, out=share_t, where=np.abs(ln_s) > 1e-15)
    EXTRA = S - 1.0
    EXTRA *= g.E_rr
    EXTRA_SUM = EXTRA.sum(axis=2)
    LOSS = EXTRA_SUM + (g.base + g.E_ot_sum)
    EXTRA *= share_t
    EXTRA_T = EXTRA.sum(axis=2)
    EXTRA_P = EXTRA_SUM - EXTRA_T
    out = []
    for mo, st in enumerate(states):
        tt, tw = TT[mo], TW[mo]
        res = dict(tt=tt, tw=tw, s_k=S[mo], ln_ft=LN_FT[mo], loss=LOSS[mo],
                   extra_t=EXTRA_T[mo], extra_p=EXTRA_P[mo], ambient_K=st.ambient_K,
                   r_t=st.r_t, r_w=st.r_w, p_g0=consts[mo][5], p_slope=st._p_abs_per_K)
        if full[mo]:
            # energy bookkeeping of the steps (vectorised; the loop above is the steps):
            # rejected and to the road (_LoadPart), th^m = (th_k + th_k+1) / 2
            s_t = tt[:, 1:] + tt[:, :-1]
            s_w = tw[:, 1:] + tw[:, :-1]
            s_w *= g.speed.wa_dur_k
            res["rejected"] = 0.5 * (np.einsum("mk,mk->m", s_t, lp.out_dur) + s_w.sum(axis=1))
            res["to_road"] = 0.5 * np.einsum("mk,mk->m", s_t, lp.road_dur)
            res["stored"] = st.c_t * (tt[:, -1] - tt[:, 0]) + st.c_w * (tw[:, -1] - tw[:, 0])
        out.append(res)
    return out



def _cumulative_plan(g: _Grid, idx: np.ndarray):
    """What :func:`cumulative_loss_J` needs of the samples ``idx`` on the grid ``g`` (kept
    with the grid: a cycle's phase bounds are the same every run): each sample's whole
    intervals before it, and for the samples inside an interval, the nodes and trapezoid
    weights of the interval's segments before them (padded with zero weights)."""
    n = g.t.size
    q = np.searchsorted(g.starts, idx, side="right") - 1
    q_end = np.where(idx == n - 1, g.nk, q)
    part = [(j, i, int(g.starts[k]), int(k)) for j, (i, k) in enumerate(zip(idx.tolist(),
                                                                          q.tolist()))
            if g.starts[k] < i < n - 1]
    width = max([i - a + 1 for _, i, a, _ in part], default=1)
    nodes = np.zeros((len(part), width), dtype=np.int64)
    wts = np.zeros((len(part), width))
    for r, (_, i, a, _) in enumerate(part):
        # sum_{j=a}^{i-1} (x_j + x_j+1) dt_j / 2 as node weights
        nodes[r, :i - a + 1] = np.arange(a, i + 1)
        wts[r, :i - a] += g.hdt[a:i]
        wts[r, 1:i - a + 1] += g.hdt[a:i]
    return (q_end, np.array([p[0] for p in part], dtype=np.int64),
            np.array([p[3] for p in part], dtype=np.int64), nodes, wts)


def cumulative_loss_J(index, series: dict, weights=None) -> dict:
    """The loss energy [J] from the grid's start to each grid sample in ``index`` (ints),
    summed over the wheels, for several series of one :func:`integrate_modes` call:
    ``series`` maps a name to ``(ThermalSeries, scaled)``; wheel (input row) i counts
    ``weights[i]`` times (default once). The trapezoids of s P_rolling + P_other, s the
    step multiplier of their segment, or s = 1 (``scaled=False``: the thermal model off).
    At the last sample it is the sum of the series' ``loss_J`` (of the base loss unscaled).
    Returns ``{name: array}``."""
    first = next(iter(series.values()))[0]
    g = first._grid
    n, nk = g.t.size, g.nk
    m = first._tt.shape[0]
    if g.identity:
        w = np.ones(m) if weights is None else np.asarray(weights, float)
    else:
        w = np.bincount(g.rows, None if weights is None else np.asarray(weights, float),
                        minlength=m).astype(float)
    idx = np.minimum(np.asarray(index, dtype=np.int64).reshape(-1), n - 1)
    key = idx.tobytes()
    plan = g.plans.get(key)
    if plan is None:
        if len(g.plans) >= 16:
            g.plans.clear()
        plan = g.plans[key] = _cumulative_plan(g, idx)
    q_end, pj, pq, nodes, wts = plan
    # every series at once: the wheels' weighted interval energies (its multipliers, or
    # none for the unscaled), their running sums from the start, at the intervals' starts
    names = list(series)
    s3 = np.empty((len(names), m, nk))
    for r, (ser, scaled) in enumerate(series.values()):
        s3[r] = ser._s_k if scaled else 1.0
    e = np.einsum("smk,mk->sk", s3, g.E_rr * w[:, None])
    e += w @ g.E_ot
    whole = np.zeros((len(names), nk + 1))
    np.cumsum(e, axis=1, out=whole[:, 1:])
    got = whole[:, q_end]
    if pj.size:
        # the part of an interval before a sample inside it, with that interval's
        # multiplier
        p_rr = np.einsum("mpl,pl->mp", g.prr[:, nodes], wts)
        p_rr *= w[:, None]
        got[:, pj] += (np.einsum("smp,mp->sp", s3[:, :, pq], p_rr)
                       + w @ np.einsum("mpl,pl->mp", g.poth[:, nodes], wts))
    return dict(zip(names, got))

_STARTS: dict = {}


def _start_state(conditions: ThermalConditions, iso_heat_W: float, pressure_exponent: float,
                 prm: ThermalParams) -> WheelThermal:
    """A one-wheel :class:`WheelThermal` at its start, for its constants (:func:`_chains`
    reads it, never steps it): kept per conditions, tyre and parameters."""
    key = (conditions, iso_heat_W, pressure_exponent, id(prm))
    got = _STARTS.get(key)
    if got is None or got.params is not prm:
        got = WheelThermal(1, conditions, iso_heat_W, pressure_exponent, prm)
        if len(_STARTS) >= 64:
            _STARTS.pop(next(iter(_STARTS)), None)
        _STARTS[key] = got
    return got


def integrate(time_s, p_rolling_W, p_other_W, speed_mps, fz_N, conditions: ThermalConditions,
              iso_heat_W: float, pressure_exponent: float,
              params: ThermalParams | None = None) -> ThermalSeries:
    """The thermal model over a recorded grid, with its feedback on the loss (one mode; see
    :func:`integrate_modes`, which takes several sets of conditions at once)."""
    return integrate_modes(time_s, p_rolling_W, p_other_W, speed_mps, fz_N, [conditions],
                           iso_heat_W, pressure_exponent, params)[0]


def integrate_modes(time_s, p_rolling_W, p_other_W, speed_mps, fz_N, conditions_list,
                    iso_heat_W: float, pressure_exponent: float,
                    params: ThermalParams | None = None, full=None,
                    distinct: bool = False, trace=None) -> list[ThermalSeries]:
    """The thermal model over a recorded grid, with its feedback on the loss.

    Parameters
    ----------
    time_s : (N,) grid [s] (increasing); p_rolling_W : (n, N) the rolling part of each
        wheel's loss at s = 1 (F_rr V_x) [W]; p_other_W : (n, N) the rest (slip) [W];
    speed_mps, fz_N : (n, N) or (N,) speed [m/s] and load [N];
    conditions_list : resolved :class:`ThermalConditions` (modes cold or warm), one result
        each (they share the rate: the intervals and conductances are computed once);
    iso_heat_W, pressure_exponent : as for :class:`WheelThermal`;
    full : per conditions, whether the whole :class:`ThermalSeries` is wanted (default all);
        False gives only the loss, its split and the segments' multipliers (a
        counterfactual);
    distinct : the caller's word that no two rows have the same inputs (the half-car's
        distinct wheels: the search for repeated rows is skipped);
    trace : optional, a tuple of arrays and numbers of which ``time_s`` and ``speed_mps``
        are functions (the half-car's: the cycle's trace and the output rate): the grid's
        and the speed's parts kept from an earlier run are found by it instead of by the
        grid's content.

    The grid's segments are grouped into thermal intervals of 1/rate_hz. On an interval the
    multiplier is held (the midpoint value of :class:`WheelThermal`), the interval's loss
    energy (trapezoids of s P_rolling + P_other on its segments) is the heat input of one
    trapezoidal step, and the conductances are their interval means (they enter the balance
    linearly, G theta, and are far from linear in V near standstill). So the loss the run
    reports and the heat the thermal masses receive are the same number. Wheels with the
    same inputs (an axle's two wheels driving straight) are integrated once.
    """
    rate = conditions_list[0].rate_hz
    if any(c.rate_hz != rate for c in conditions_list):
        raise ValueError("integrate_modes: the conditions must share one rate")
    t = np.asarray(time_s, float)
    n_all = np.asarray(p_rolling_W).shape[0]
    prr_all = np.asarray(p_rolling_W, float).reshape(n_all, -1)
    shape = prr_all.shape
    poth_all = np.broadcast_to(np.asarray(p_other_W, float), shape)
    fz_all = np.broadcast_to(np.asarray(fz_N, float), shape)
    if distinct:
        rows = pick = list(range(n_all))
    else:
        # the distinct wheels (an axle's two wheels driving straight share their inputs)
        v_all = np.broadcast_to(np.asarray(speed_mps, float), shape)
        rows, pick = [], []
        head = slice(0, 64)             # most distinct rows differ there: a quick reject
        for i in range(n_all):
            for j, q in enumerate(pick):
                if all(np.array_equal(x[i, head], x[q, head]) for x in (prr_all, fz_all)) and all(
                        np.array_equal(x[i], x[q]) for x in (prr_all, poth_all, v_all, fz_all)):
                    rows.append(j)
                    break
            else:
                rows.append(len(pick))
                pick.append(i)
    everyone = pick == list(range(n_all))
    prr, poth, fz = ((x if everyone else x[pick]) for x in (prr_all, poth_all, fz_all))
    sp = np.abs(np.asarray(speed_mps, float))
    sp = sp.reshape(1, -1) if sp.ndim == 1 else sp.reshape(n_all, -1)[pick]
    prm = params or DEFAULT_PARAMS
    g = _grid_sums(t, rate, prr, poth, sp, fz, prm, trace)
    g.rows, g.identity = rows, rows == list(range(n_all))
    states = [_start_state(c, float(iso_heat_W), float(pressure_exponent), prm)
              for c in conditions_list]
    full = [True] * len(conditions_list) if full is None else [bool(f) for f in full]
    return [ThermalSeries(g, chain) for chain in _chains(g, states, full)]


class MultibodyThermal:
    """The thermal model beside a multibody step loop, at a slow fixed rate.

    The loop calls :meth:`update` every ``every`` steps (a multiple of its control steps, so
    the chassis speed is fresh): the heat each wheel's tyre dissipated since the last update
    is read from the tyre set's accumulated loss energy (``tyres.loss_energy_J``, every loss
    mechanism of the tyre model after ``rr_scale``), the multipliers go back to
    ``tyres.rr_scale``. :meth:`sample` keeps the state at the output samples; :meth:`finish`
    books the heat after the last update. The tyre set needs only: ``loss_energy_J``,
    ``fz_N`` (the last recorded loads) and ``rr_scale``.
    """

    def __init__(self, thermal: WheelThermal, dt_s: float, control_every: int):
        self.wt = thermal
        per = max(1, int(round(1.0 / (thermal.conditions.rate_hz * dt_s))))
        self.every = max(control_every, control_every * int(round(per / control_every)))
        self.dt_s = dt_s
        self.last_sum = [0.0] * thermal.n
        self.last_step = 0
        self.samples: list[tuple] = []
        self.next_step = self.every

    def start(self, tyres) -> None:
        """At the start of the measured run: sums from now on; the first multipliers."""
        self.last_sum = [float(x) for x in tyres.loss_energy_J]
        self.last_step = 0
        self._push(tyres)

    def _push(self, tyres) -> None:
        rr = tyres.rr_scale
        for i, x in enumerate(self.wt.scale):
            rr[i] = x

    def update(self, step: int, tyres, speed_mps: float) -> None:
        """One thermal step covering the loop's steps since the last one."""
        n_steps = step - self.last_step
        if n_steps <= 0:
            return
        dt = self.dt_s
        sums = [float(x) for x in tyres.loss_energy_J]
        heat = [a - b for a, b in zip(sums, self.last_sum)]
        fz = [float(x) for x in tyres.fz_N]
        self.wt.update(n_steps * dt, heat, [speed_mps] * self.wt.n, fz)
        self.last_sum, self.last_step = sums, step
        self.next_step = step + self.every
        self._push(tyres)

    def finish(self, step: int, tyres, speed_mps: float) -> None:
        self.update(step, tyres, speed_mps)

    def sample(self) -> None:
        """Keep the state of an output row (the temperatures above ambient and the
        multipliers as they are; :meth:`columns` derives the outputs from them: this runs
        at the output rate, 10 Hz of simulated time)."""
        wt = self.wt
        self.samples.append((*wt.th_t, *wt.th_w, *wt.scale))

    def columns(self, wheels=WHEEL_NAMES) -> dict:
        """The sampled states as time-series columns (the names of :func:`series_columns`):
        the formulas of :class:`WheelThermal`'s ``tread_temp_K``, ``gas_temp_K`` and
        ``pressure_Pa``, on the whole series."""
        wt = self.wt
        n = wt.n
        a = np.array(self.samples, dtype=float).reshape(len(self.samples), 3, n).T.copy()
        tt, tw, sc = a[:, 0], a[:, 1], a[:, 2]            # (n, rows) each
        r_t_tt, r_w_tw = wt.r_t * tt, wt.r_w * tw
        gas = r_t_tt + wt.ambient_K
        gas += r_w_tw                                     # T_amb + r_t th_t + r_w th_w
        gas -= ZERO_C_K
        press = r_t_tt + r_w_tw                           # th_g
        press += wt.ambient_K
        press *= wt._p_abs_per_K
        press -= P_ATM_PA
        press /= 1e3
        tread = tt + wt.ambient_K
        tread -= ZERO_C_K
        out = {}
        for i, w in enumerate(wheels):
            out[f"tread_temp_{w}_degC"] = tread[i]
            out[f"gas_temp_{w}_degC"] = gas[i]
            out[f"inflation_pressure_{w}_kPa"] = press[i]
            out[f"rr_scale_{w}"] = sc[i]
        return out

    def heat_balance(self) -> dict:
        wt = self.wt
        return {"heat_in_J": float(sum(wt.heat_in_J)),
                "stored_J": float(sum(wt.stored_J(i) for i in range(wt.n))),
                "rejected_J": float(sum(wt.rejected_J)),
                "to_road_J": float(sum(wt.to_road_J))}


def iso_heat_W(tyre) -> float:
    """A tyre model's loss at ISO 28580 conditions (RRC_iso Fz_iso V_iso) [W]: the heat of
    the calibration point (kept on the model object: the EBM's full solver costs ms)."""
    cached = getattr(tyre, "_iso_heat_W", None)
    if cached is None:
        cached = float(tyre.rrc_iso) * ISO_LOAD_N * ISO_SPEED_MPS
        try:
            tyre._iso_heat_W = cached
        except AttributeError:
            pass
    return cached


def series_columns(tser: ThermalSeries, rows=None, wheels=WHEEL_NAMES) -> dict:
    """Time-series columns of a :class:`ThermalSeries` per wheel (``rows[i]``: the series
    row of wheel i): tread and gas temperature [degC], gauge pressure [kPa], the multiplier
    [-] (its pressure factor follows from the pressure, :func:`rr_pressure_factor`)."""
    return tser.columns(rows, wheels)


def state_summary(tser: ThermalSeries, rows=None, wheels=WHEEL_NAMES) -> dict:
    """End and peak tread temperature [degC] and end pressure [kPa] per wheel."""
    rows = list(range(len(wheels))) if rows is None else rows
    t_end, t_max, p_end = tser.end_state()
    return {"tread_temp_end_degC": {w: t_end[r] - ZERO_C_K for w, r in zip(wheels, rows)},
            "tread_temp_max_degC": t_max - ZERO_C_K,
            "inflation_pressure_end_kPa": {w: p_end[r] / 1e3 for w, r in zip(wheels, rows)}}


def heat_balance(tser: ThermalSeries, rows=None) -> dict:
    """Heat input, stored, rejected and to the road, summed over the wheels [J]."""
    rows = list(range(tser.loss_J.size)) if rows is None else rows
    out = {}
    for key, x in (("heat_in_J", tser.loss_J), ("stored_J", tser.heat_stored_J),
                   ("rejected_J", tser.heat_rejected_J), ("to_road_J", tser.heat_to_road_J)):
        v = x.tolist()
        out[key] = float(sum(v[r] for r in rows))
    return out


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


# ---------------------------------------------------------------------------------------
def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m mjroll.tyre.thermal",
                                 description="the thermal model's calibration and figures")
    ap.add_argument("--calibrate", action="store_true",
                    help="print the sensitivity a that reproduces ISO 28580's Kt")
    args = ap.parse_args(argv)
    params = ThermalParams()
    heat = 0.0090 * ISO_LOAD_N * ISO_SPEED_MPS
    if args.calibrate:
        a = calibrate_sensitivity(params, heat)
        print(f"rr_sensitivity_per_K = {a:.6g}  (Kt = {ISO_KT_PER_K} /K at 25 degC)")
        params = replace(params, rr_sensitivity_per_K=a)
    ref = iso_reference(params, heat, -0.4)
    print(f"ISO 28580 warm-up (30 min, 80 km/h, {ISO_LOAD_N:.0f} N, 25 degC): tyre "
          f"{ref.tyre_temp_K - ZERO_C_K:.2f} degC, gas {ref.gas_temp_K - ZERO_C_K:.2f} degC, "
          f"wheel {ref.wheel_temp_K - ZERO_C_K:.2f} degC, pressure {ref.pressure_Pa / 1e3:.1f} kPa")
    print(f"Kt of the model: {model_kt(params, heat, -0.4):.5f} /K")
    taus = time_constants(ISO_SPEED_MPS, ISO_LOAD_N, heat, params)
    print("time constants at ISO conditions [s]: " + ", ".join(f"{x:.1f}" for x in taus))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
