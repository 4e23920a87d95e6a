"""Vehicle definition: the paper's data, derived closed forms, validation naming the key."""

import math
import pickle
import tomllib

import pytest

from mjroll.errors import InputError
from mjroll.vehicle import (GRAVITY_MPS2, default_vehicle, load_vehicle, vehicle_from_dict)


def test_default_is_the_papers_suv():
    v = default_vehicle()
    assert (v.mass_kg, v.lf_m, v.lr_m, v.cg_height_m, v.iyy_kgm2) == (1936, 1.301, 1.473,
                                                                        0.506, 3477)
    assert (v.ixx_kgm2, v.izz_kgm2) == (1500, 4400)
    # Table 3 gives axle values: 2 k_f = 33 000, 2 k_r = 56 000, 2 c_f = 9000, 2 c_r = 7000.
    assert 2 * v.front.stiffness_N_per_m == 33000 and 2 * v.rear.stiffness_N_per_m == 56000
    assert 2 * v.front.damping_Ns_per_m == 9000 and 2 * v.rear.damping_Ns_per_m == 7000
    assert v.driven_axle == "front" and v.aero.enabled is False


def test_static_axle_loads_match_the_reference_figures():
    f, r = default_vehicle().static_axle_loads_N()
    assert round(f) == 10085 and round(r) == 8907
    assert f + r == pytest.approx(1936 * GRAVITY_MPS2, rel=1e-12)
    # load transfer m h / L: 353 N per m/s^2 (docs/references.md)
    assert round(default_vehicle().derived()["load_transfer_N_per_mps2"]) == 353


def test_roundtrip_toml_and_pickle(tmp_path):
    v = default_vehicle()
    path = tmp_path / "v.toml"
    path.write_text(v.to_toml())
    assert load_vehicle(path) == v
    assert pickle.loads(pickle.dumps(v)) == v
    assert load_vehicle(None) is v and load_vehicle(v) is v


def _base_dict():
    return tomllib.loads(default_vehicle().to_toml())


def test_minimal_file_takes_optional_keys_from_default(tmp_path):
    path = tmp_path / "min.toml"
    path.write_text("""
[body]
mass_kg = 1500
ixx_kgm2 = 500
iyy_kgm2 = 2000
izz_kgm2 = 2500
cg_height_m = 0.55
cg_to_front_axle_m = 1.2
cg_to_rear_axle_m = 1.5
[axle.front]
stiffness_N_per_m = 20000
damping_Ns_per_m = 2000
[axle.rear]
stiffness_N_per_m = 22000
damping_Ns_per_m = 2100
""")
    v = load_vehicle(path)
    assert v.mass_kg == 1500.0 and v.front.track_m == default_vehicle().front.track_m
    f, r = v.static_axle_loads_N()
    assert f == pytest.approx(1500 * 9.81 * 1.5 / 2.7)


@pytest.mark.parametrize("edit, key, words", [
    (lambda d: d["body"].__setitem__("mass_kg", -5.0), "body.mass_kg", "> 0"),
    (lambda d: d["body"].__setitem__("cg_to_front_axle_m", 0.0), "body.cg_to_front_axle_m", "> 0"),
    (lambda d: d["body"].__setitem__("iyy_kgm2", "heavy"), "body.iyy_kgm2", "number"),
    (lambda d: d["body"].__setitem__("mass_kg", True), "body.mass_kg", "number"),
    (lambda d: d["body"].__setitem__("mass_kg", math.nan), "body.mass_kg", "finite"),
    (lambda d: d["body"].pop("cg_height_m"), "body.cg_height_m", "missing"),
    (lambda d: d["body"].__setitem__("masss_kg", 1.0), "body.masss_kg", "unknown"),
    (lambda d: d.__setitem__("colour", "red"), "colour", "unknown"),
    (lambda d: d["axle"]["rear"].__setitem__("damping_Ns_per_m", -1.0),
     "axle.rear.damping_Ns_per_m", ">= 0"),
    (lambda d: d["axle"].pop("front"), "axle.front", "missing"),
    (lambda d: d["driveline"].__setitem__("brake_front_share", 1.5),
     "driveline.brake_front_share", "between 0 and 1"),
    (lambda d: d["driveline"].__setitem__("driven_axle", "middle"), "driveline.driven_axle",
     "front"),
    (lambda d: d["aero"].__setitem__("enabled", 1), "aero.enabled", "true or false"),
    (lambda d: d["axle"]["front"].__setitem__("unsprung_mass_kg", 1000.0),
     "axle.front.unsprung_mass_kg", "less than"),
])
def test_bad_values_name_the_key(tmp_path, edit, key, words):
    d = _base_dict()
    edit(d)
    path = tmp_path / "bad.toml"
    from mjroll.vehicle import _toml_value  # noqa: F401 (the writer is exercised by to_toml)
    path.write_text(_dump(d))
    with pytest.raises(InputError) as exc:
        load_vehicle(path)
    msg = str(exc.value)
    assert str(path) in msg and f"key {key}" in msg and words in msg


def _dump(d, prefix=""):
    """Tiny TOML writer for nested test dicts (values first, then sub-tables)."""
    from mjroll.vehicle import _toml_value
    out = []
    for k, v in d.items():
        if not isinstance(v, dict):
            out.append(f"{k} = {_toml_value(v) if not (isinstance(v, float) and math.isnan(v)) else 'nan'}")
    for k, v in d.items():
        if isinstance(v, dict):
            out.append(f"[{prefix}{k}]")
            out.append(_dump(v, f"{prefix}{k}."))
    return "\n".join(out)


def test_unreadable_files(tmp_path):
    with pytest.raises(InputError, match="no such file"):
        load_vehicle(tmp_path / "missing.toml")
    bad = tmp_path / "broken.toml"
    bad.write_text("[body\nmass_kg = 3")
    with pytest.raises(InputError, match="not valid TOML"):
        load_vehicle(bad)


def test_dict_api_reports_source():
    with pytest.raises(InputError, match="mine.*key body"):
        vehicle_from_dict({}, source="mine")


def test_cli_vehicle_show(capsys, tmp_path):
    import json

    from mjroll.cli import main
    assert main(["vehicle", "show", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["body"]["mass_kg"] == 1936.0
    assert round(d["derived"]["static_axle_load_front_N"]) == 10085
    bad = tmp_path / "bad.toml"
    bad.write_text("[body]\nmass_kg = -1\n")
    assert main(["vehicle", "show", "--vehicle", str(bad)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "body.mass_kg" in err[0]


# --- [suspension]: the multibody model's variant and elastic elements (issue 12) ---------------
def test_suspension_section_reads_and_round_trips(tmp_path):
    d = _base_dict()
    d["suspension"] = {"model": "rigid", "rack_stiffness_N_per_m": 5e6,
                       "anti_roll_bar_front_Nm_per_deg": 900.0, "steering_ratio": 14.5,
                       "bushings": {"front": {"LCA_B": {"radial_N_per_m": 3e6,
                                                        "loss_factor": 0.3}},
                                    "rear": {"TIEROD": {"axial_N_per_m": 8e6}}}}
    v = vehicle_from_dict(d, source="s.toml", base=default_vehicle())
    assert v.suspension.model == "rigid" and v.suspension.steering_ratio == 14.5
    ov = v.suspension.overrides()
    assert ov == {"bushings": {"front": {"LCA_B": {"radial_Npm": 3e6, "loss_factor": 0.3}},
                               "rear": {"TIEROD": {"axial_Npm": 8e6}}},
                  "rack_stiffness_Npm": 5e6, "anti_roll_bar_Nm_per_deg": {"front": 900.0}}
    path = tmp_path / "s.toml"
    path.write_text(v.to_toml())
    assert load_vehicle(path) == v
    assert default_vehicle().suspension.overrides() is None


@pytest.mark.parametrize("section, message", [
    ({"model": "soft"}, "suspension.model"),
    ({"rack_stiffness_N_per_m": -1.0}, "suspension.rack_stiffness_N_per_m"),
    ({"steering_ratio": 60.0}, "suspension.steering_ratio"),
    ({"steering_ratio": 7.9}, "suspension.steering_ratio"),
    ({"steering_ratio": "16:1"}, "suspension.steering_ratio"),
    ({"bushings": {"middle": {}}}, "suspension.bushings.middle"),
    ({"bushings": {"front": {"UCA_F": {}}}}, "suspension.bushings.front.UCA_F"),
    ({"bushings": {"rear": {"LCA_F": {"radial_N_per_m": "stiff"}}}},
     "suspension.bushings.rear.LCA_F.radial_N_per_m"),
    ({"bushings": {"front": {"TOP_MOUNT": {"axial_N_per_m": 1e6}}}},
     "suspension.bushings.front.TOP_MOUNT.axial_N_per_m"),
    ({"bushings": {"front": {"LCA_F": {"loss_factor": 2.0}}}},
     "suspension.bushings.front.LCA_F.loss_factor"),
])
def test_suspension_errors_name_the_key(section, message):
    d = _base_dict()
    d["suspension"] = section
    with pytest.raises(InputError) as exc:
        vehicle_from_dict(d, source="bad.toml", base=default_vehicle())
    assert "bad.toml" in str(exc.value) and message in str(exc.value)


def test_suspension_overrides_reach_the_model():
    """A vehicle file's bushing and rack values end up in the compiled MJCF's joints."""
    import mujoco

    from mjroll.multibody.model import load_model

    d = _base_dict()
    d["suspension"] = {"rack_stiffness_N_per_m": 5e6,
                       "bushings": {"rear": {"TIEROD": {"axial_N_per_m": 8e6}}}}
    v = vehicle_from_dict(d, source="s.toml", base=default_vehicle())
    model, info = load_model(overrides=v.suspension.overrides())
    j = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, "bush_tierod_RL")
    assert model.jnt_stiffness[j] == pytest.approx(8e6)
    assert model.jnt_stiffness[info.rack_joint] == pytest.approx(5e6)
