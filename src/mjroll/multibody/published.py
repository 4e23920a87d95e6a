"""Published ranges of suspension kinematics and compliance for production cars of the class,
each with its source, and the check of the model's figures against them (docs/kc.md).

Kinds of source, kept apart because they do not weigh the same:

* ``"published"``: a stated range for production vehicles from an engineering source;
* ``"brief"``: the project's own target range for the class (no public source
  for it was found with the project's search tools; SAE 980897 and the textbooks it names
  are not readable here);
* ``"course"``: the targets of a vehicle-dynamics course's K&C exercise (Skill-Lync, as
  encoded in a public repository): indicative only, kept where no measurement was found;
* ``"data point"``: a real car's value, not a range.

Every range is asserted on the default car (``tests/test_kc.py``,
``tests/test_kinematics.py``); ``cite`` is the short form ``mjroll kc`` prints.

Units are those of the report (:func:`mjroll.multibody.kc.kc_report`): degrees,
millimetres, kilonewtons, per cent.
"""

from __future__ import annotations

from dataclasses import dataclass

RACE_RC = ("RACE software, 'Roll Centre Height' lesson (race.software/ulp_lesson/roll-centre-"
           "height): 'On front axles they typically range between 0-100mm and on rear axles "
           "typically between 50-150mm ... SUV's towards the upper end'")
RACE_TORQUE = ("RACE software, 'Tyre Torque Compliance' lesson (race.software/ulp_lesson/tyre-"
               "torque-compliance): 'Production vehicles would typically have tyre aligning "
               "torque compliance values between 0.5 Deg/kNm - 1.5 Deg/kNm'")
SD_BUMP = ("suspensiondesigner.com, 'KPI - Bump/Roll Steer': 'Typically production cars have "
           "front bump steer in the -2 to -10 Deg/m range and rear bump steer between 0 and 4 "
           "Deg/m' (toe-out in bump at the front, toe-in at the rear: understeer)")
BARTON_KPO = ("Barton & Fieldhouse, Automotive Chassis Engineering (Springer 2018), sec. 3.1.5.3: "
              "'In practice the KPO [kingpin offset, scrub radius] varies from small positive to "
              "small negative values'; negative for brake stability on split friction (read "
              "here as |r_s| <= 20 mm)")
SUGIYARTO = ("Sugiyarto, Perawatan & Perbaikan Sistem Chasis Kendaraan (Politeknik Negeri "
             "Jakarta press), p. 79: 'Sudut caster umumnya: 3-8 derajat' (caster usually "
             "3-8 deg); the project's target: ordinary cars 4-5 deg")
BRIEF = "the project's target range for a production mid-size SUV (no public source found)"
SKILL = ("Skill-Lync K&C/understeer-budget exercise targets, as encoded in a public "
         "repository's KCConstraints (indicative: a course's targets, not measurements)")
OLSCHEWSKI = ("Olschewski & Fang, 'Evaluation of Vehicle Lateral and Longitudinal Dynamic "
              "Behavior of the New Package-Saving Multi-Link Torsion Axle (MLTA) for BEVs', "
              "World Electric Vehicle Journal 15(7):310, 2024 (doi:10.3390/wevj15070310): K&C "
              "rig measurements of a B-class production car's rear axle and the MLTA "
              "prototype in it, lateral force compliance steer of magnitude 0.01 and "
              "0.05 deg/kN, camber compliance 0.18 and 0.30 deg/kN (the two variants); the "
              "range is the span of the two, taken in the understeer sense (the paper's own "
              "sign convention was not checked)")
REIMPELL = ("Reimpell, Stoll & Betzler, The Automotive Chassis, 2nd ed. (Butterworth-"
            "Heinemann 2001), Fig. 3.64: a multilink rear axle (Mercedes S-class) toes in by "
            "10' under 1.89 kN of braking, about 0.09 deg/kN")
MONOTONIC = ("the project's brief: camber monotonic over the +-80 mm analysed, negative in "
             "bump (no reversal of the curve near full bump)")
E90 = ("BMW E90 McPherson front (SAE 2007-01-0818 via Project Chrono, BSD-3): kingpin "
       "inclination 12.0 deg, computed from its hardpoint table (Chrono's data/vehicle/BMW_E90 files)")


@dataclass(frozen=True)
class Range:
    """One published range: ``figure`` in the report's ``section`` (``"kinematics"`` or
    ``"compliance"``) for ``axle``, from ``low`` to ``high`` in ``unit``."""

    section: str
    axle: str
    figure: str
    low: float
    high: float
    unit: str
    kind: str
    source: str
    cite: str = ""

    def contains(self, value: float) -> bool:
        return self.low <= value <= self.high


RANGES = (
    # --- kinematics at ride height (rigid joints; mjroll kinematics) ------------------------
    Range("kinematics", "front", "caster_deg", 3.0, 8.0, "deg", "published", SUGIYARTO,
          "Sugiyarto p. 79"),
    Range("kinematics", "front", "trail_mm", 15.0, 40.0, "mm", "brief", BRIEF, "project brief"),
    Range("kinematics", "front", "kingpin_deg", 10.0, 15.0, "deg", "data point",
          E90 + "; the range is that value +-20 %", "BMW E90 +-20 %"),
    Range("kinematics", "front", "scrub_radius_mm", -20.0, 20.0, "mm", "published", BARTON_KPO,
          "Barton & Fieldhouse 3.1.5.3"),
    Range("kinematics", "front", "anti_dive_pct", 0.0, 50.0, "%", "brief",
          BRIEF + ": 0 to 50 %, often 20-30 % (at the 65 % front brake share)", "project brief"),
    Range("kinematics", "front", "anti_lift_traction_pct", 0.0, 25.0, "%", "brief",
          BRIEF + ": small, of the same sign as the anti-dive", "project brief"),
    Range("kinematics", "rear", "anti_lift_brake_pct", 0.0, 50.0, "%", "brief",
          BRIEF + " (at the 35 % rear brake share)", "project brief"),
    Range("kinematics", "rear", "side_view_swing_arm_mm", 1500.0, 1e9, "mm", "brief",
          BRIEF + ": side-view swing arms of metres", "project brief"),
    Range("kinematics", "front", "roll_centre_height_mm", 30.0, 100.0, "mm", "published",
          RACE_RC + "; the project's target: 30-100 mm", "RACE"),
    Range("kinematics", "rear", "roll_centre_height_mm", 50.0, 150.0, "mm", "published", RACE_RC,
          "RACE"),
    Range("kinematics", "front", "bump_steer_deg_per_m", -10.0, -2.0, "deg/m", "published",
          SD_BUMP + "; the project's target: |bump steer| < 0.05 deg per 10 mm", "suspensiondesigner"),
    Range("kinematics", "rear", "bump_steer_deg_per_m", 0.0, 4.0, "deg/m", "published", SD_BUMP,
          "suspensiondesigner"),
    Range("kinematics", "front", "camber_monotonic_in_travel", 1.0, 1.0, "true", "brief",
          MONOTONIC, "project brief"),
    Range("kinematics", "rear", "camber_monotonic_in_travel", 1.0, 1.0, "true", "brief",
          MONOTONIC, "project brief"),
    # --- compliance (the compliant suspension on the K&C rig; mjroll kc) --------------------
    Range("compliance", "front", "brake_steer_toe_in_deg_per_kN", 0.03, 0.15, "deg/kN",
          "brief", BRIEF + ": brake steer at the contact patch of order 0.03-0.15 deg/kN; "
          "toe-in as designed here (stable braking, split friction)", "project brief"),
    Range("compliance", "rear", "brake_steer_toe_in_deg_per_kN", 0.03, 0.15, "deg/kN",
          "brief", BRIEF + "; toe-in at the rear (a rear axle that toes out under braking "
          "destabilises the car); a measured rear axle inside it: " + REIMPELL,
          "project brief; Reimpell Fig. 3.64"),
    Range("compliance", "front", "lateral_steer_understeer_deg_per_kN", 0.008, 0.05, "deg/kN",
          "course", SKILL + "; understeer sense (" + BRIEF + ")", "Skill-Lync course"),
    Range("compliance", "rear", "lateral_steer_understeer_deg_per_kN", 0.01, 0.05, "deg/kN",
          "published", OLSCHEWSKI + "; the course's target is 0.015-0.04 (" + SKILL + ")",
          "Olschewski & Fang 2024"),
    Range("compliance", "front", "lateral_camber_deg_per_kN", 0.1, 0.3, "deg/kN", "course",
          SKILL, "Skill-Lync course"),
    Range("compliance", "rear", "lateral_camber_deg_per_kN", 0.15, 0.4, "deg/kN", "course",
          SKILL + "; measured rear axles inside it: 0.18 and 0.30 deg/kN, " + OLSCHEWSKI,
          "Skill-Lync course; Olschewski & Fang 0.18-0.30"),
    Range("compliance", "front", "aligning_steer_parallel_deg_per_kNm", 0.5, 1.5, "deg/kNm",
          "published", RACE_TORQUE, "RACE"),
    Range("compliance", "rear", "aligning_steer_parallel_deg_per_kNm", 0.5, 1.5, "deg/kNm",
          "published", RACE_TORQUE, "RACE"),
    Range("compliance", "front", "bump_steer_deg_per_m", -10.0, -2.0, "deg/m", "published",
          SD_BUMP, "suspensiondesigner"),
    Range("compliance", "rear", "bump_steer_deg_per_m", 0.0, 4.0, "deg/m", "published", SD_BUMP,
          "suspensiondesigner"),
    Range("compliance", "front", "roll_steer_understeer_pct", 3.0, 6.5, "%", "course", SKILL,
          "Skill-Lync course"),
    Range("compliance", "rear", "roll_steer_understeer_pct", 3.0, 8.0, "%", "course", SKILL,
          "Skill-Lync course"),
    Range("compliance", "front", "roll_camber_ground_pct", 80.0, 90.0, "%", "course", SKILL,
          "Skill-Lync course"),
    Range("compliance", "rear", "roll_camber_ground_pct", 50.0, 65.0, "%", "course", SKILL,
          "Skill-Lync course"),
)


def check(report: dict) -> list[dict]:
    """Every range beside the model's figure: ``[{section, axle, figure, value, low, high,
    unit, kind, source, inside}]`` (``value`` None when the report lacks the figure)."""
    out = []
    for r in RANGES:
        value = report.get(r.section, {}).get(r.axle, {}).get(r.figure)
        if isinstance(value, bool):
            value = float(value)
        out.append({"section": r.section, "axle": r.axle, "figure": r.figure,
                    "value": value, "low": r.low, "high": r.high, "unit": r.unit,
                    "kind": r.kind, "source": r.source, "cite": r.cite,
                    "inside": None if value is None else r.contains(value)})
    return out
