"""FrameSampler on a small MuJoCo model: sampling grid, poses, and the 3D entities."""

from __future__ import annotations

import numpy as np
import pytest

mujoco = pytest.importorskip("mujoco")
pytest.importorskip("rerun")
from rerun.chunk import RrdReader

from mjroll import record
from mjroll.record import WHEELS

CORNER_POS = {"FL": (1.3, 0.8), "FR": (1.3, -0.8), "RL": (-1.5, 0.8), "RR": (-1.5, -0.8)}


def model_xml() -> str:
    """A box chassis on a free joint, four wheels on spin hinges, a lower arm's hardpoints."""
    wheels = []
    for w, (x, y) in CORNER_POS.items():
        s = 1 if y > 0 else -1
        wheels.append(f"""
      <site name="LCA_F_{w}" pos="{x + 0.25} {0.35 * s} -0.2"/>
      <site name="LCA_B_{w}" pos="{x - 0.05} {0.37 * s} -0.25"/>
      <body name="wheel_{w}" pos="{x} {y} -0.14">
        <joint name="spin_{w}" type="hinge" axis="0 1 0"/>
        <geom type="cylinder" size="0.367 0.1" euler="90 0 0" mass="20"/>
        <site name="SPINDLE_{w}" pos="0 0 0"/>
        <site name="LCA_U_{w}" pos="0 {-0.09 * s} -0.1"/>
      </body>""")
    return f"""<mujoco>
  <option timestep="0.001" gravity="0 0 0"/>
  <worldbody>
    <body name="chassis" pos="0 0 0.5">
      <freejoint name="chassis_free"/>
      <geom type="box" size="2 0.8 0.3" mass="1500"/>{''.join(wheels)}
    </body>
  </worldbody>
</mujoco>"""


@pytest.fixture(scope="module")
def sampled(tmp_path_factory):
    model = mujoco.MjModel.from_xml_string(model_xml())
    data = mujoco.MjData(model)
    v_mps, omega = 5.0, 5.0 / 0.367
    data.qvel[0] = v_mps
    for w in WHEELS:
        j = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, f"spin_{w}")
        data.qvel[model.jnt_dofadr[j]] = omega
    mujoco.mj_forward(model, data)
    sampler = record.FrameSampler(rate_hz=50.0, duration_s=0.2)   # grows past its guess
    sampler.bind(model)
    wheel_bodies = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, f"wheel_{w}")
                    for w in WHEELS]
    t0 = 3.0  # the run's clock starts after a settling phase, not at data.time
    chassis = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "chassis")
    spin_fl_qadr = model.jnt_qposadr[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT,
                                                       "spin_FL")]
    truth = []  # what the sampler should have copied, taken every 20th step (50 Hz)
    for step in range(1001):
        t = t0 + step * model.opt.timestep
        # As the multibody loop does: sample after mj_step1, whose kinematics match qpos.
        mujoco.mj_step1(model, data)
        # A "tyre force" written where a tyre element would write it.
        data.xfrc_applied[wheel_bodies, :3] = (100.0, 0.0, 4000.0)
        if t >= sampler.next_time_s:
            sampler.sample(data, t)
        if step % 20 == 0:
            truth.append((data.xpos[chassis].copy(), data.xquat[wheel_bodies].copy(),
                          data.site_xpos.copy(), float(data.qpos[spin_fl_qadr])))
        mujoco.mj_step2(model, data)
    frames = sampler.frames()
    ts = {"time_s": frames.time_s, "speed_mps": np.full(len(frames), v_mps),
          **{f"toe_{w}_deg": np.zeros(len(frames)) for w in WHEELS}}
    path = tmp_path_factory.mktemp("smp") / "mb.rrd"
    record.record_run(path, ts, frames=frames, exaggerate=5.0)
    return frames, path, v_mps, omega, t0, truth


def test_sampling_grid(sampled):
    frames, *_ = sampled
    # 1 s of steps from t0 = 3 s at 50 Hz: 3.00, 3.02, ..., 4.00 -> 51 samples.
    assert len(frames) == 51
    np.testing.assert_allclose(frames.time_s, 3.0 + np.arange(51) / 50.0, atol=1e-9)


def test_sampled_poses_are_the_states_at_the_sample_times(sampled):
    frames, _, _, omega, _, truth = sampled
    np.testing.assert_array_equal(frames.chassis_pos_m, [x[0] for x in truth])
    np.testing.assert_array_equal(frames.wheel_quat_wxyz, [x[1] for x in truth])
    np.testing.assert_array_equal(frames.site_pos_m, [x[2] for x in truth])
    assert set(frames.site_names) == {f"{p}_{w}" for p in ("LCA_F", "LCA_B", "LCA_U", "SPINDLE")
                                      for w in WHEELS}
    np.testing.assert_allclose(frames.tyre_force_N[:, :, 2], 4000.0)
    np.testing.assert_allclose(frames.wheel_axis_local, np.tile([0.0, 1.0, 0.0], (4, 1)))
    # The wheel's rotation relative to the chassis, from the sampled quaternions, is the
    # spin hinge's angle (qpos), which turns at about omega.
    r_c = record.quat_to_matrix(frames.chassis_quat_wxyz)
    r_w = record.quat_to_matrix(frames.wheel_quat_wxyz[:, 0])
    rel = np.swapaxes(r_c, 1, 2) @ r_w
    angle = np.unwrap(np.arctan2(rel[:, 0, 2], rel[:, 0, 0]))
    spin = np.array([x[3] for x in truth])
    np.testing.assert_allclose(angle, spin - spin[0], atol=1e-9)
    assert angle[-1] == pytest.approx(omega * 1.0, rel=0.1)


def test_scene_entities_and_values(sampled):
    _, path, *_ = sampled
    batches = {}
    for ch in RrdReader(path).stream():
        if not ch.is_static:
            batches.setdefault(ch.entity_path, []).append(ch.to_record_batch())
    assert {"/world/chassis", "/world/chassis/suspension", "/world/chassis/tyre_force"} | \
        {f"/world/chassis/wheel_{w}" for w in WHEELS} <= set(batches)
    # One lower-arm strip per corner (LCA_F, LCA_U, LCA_B), in the chassis frame: the arm's
    # chassis pivots are fixed there, the ball joint on the (spinning) wheel body is not.
    strips = [s for b in batches["/world/chassis/suspension"]
              for s in b.column("LineStrips3D:strips").to_pylist()]
    assert len(strips[0]) == 4 and all(len(s) == 3 for s in strips[0])
    np.testing.assert_allclose(strips[0][0][0], (1.55, 0.35, -0.2), atol=3e-4)
    # Tyre-force arrows: 4000 N up at 1e-4 m/N -> 0.4 m, in the chassis frame.
    vec = [a for b in batches["/world/chassis/tyre_force"]
           for a in b.column("Arrows3D:vectors").to_pylist()]
    np.testing.assert_allclose(np.array(vec[0])[:, 2], 0.4, atol=1e-6)
    np.testing.assert_allclose(np.array(vec[0])[:, 0], 0.01, atol=1e-6)


def test_suv_model_hardpoints_give_every_suspension_strip(tmp_path):
    """The MJCF SUV's site names match the strips the recorder draws (names are the
    contract between mjcf/suv.xml and mjroll.record)."""
    from mjroll.resources import data_file

    try:
        path = data_file("mjcf", "suv.xml")
    except FileNotFoundError:
        pytest.skip("mjcf/suv.xml not in this tree")
    model = mujoco.MjModel.from_xml_path(str(path))
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    sampler = record.FrameSampler(50.0)
    sampler.bind(model)
    sampler.sample(data, 0.0)
    frames = sampler.frames()
    parts = {}
    for corner, part, _ in frames.suspension_strips():
        parts.setdefault(corner, []).append(part)
    # McPherson front: arm, strut, upright, tie rod; double wishbone rear: two arms, upright,
    # toe link, damper, spring.
    for w in ("FL", "FR"):
        assert sorted(parts[w]) == ["lca", "strut", "tierod", "upright"]
    for w in ("RL", "RR"):
        assert sorted(parts[w]) == ["lca", "shock", "spring", "tierod", "uca", "upright"]
    # Left and right mirror each other in the design pose (y -> -y), in the chassis frame.
    names = frames.site_names
    pos = dict(zip(names, frames.site_pos_m[0]))
    for n in names:
        if n.endswith("_FL") and n.replace("_FL", "_FR") in pos:
            np.testing.assert_allclose(pos[n] * (1, -1, 1), pos[n.replace("_FL", "_FR")],
                                       atol=1e-6)


def test_rebinding_starts_a_new_recording():
    model = mujoco.MjModel.from_xml_string(model_xml())
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    sampler = record.FrameSampler(rate_hz=10.0, duration_s=0.05)
    sampler.bind(model)
    for t in (0.0, 0.1, 0.1, 0.2):   # the repeated 0.1 s is ignored
        sampler.sample(data, t)
    assert len(sampler) == 3 and sampler.next_time_s == pytest.approx(0.3, abs=1e-5)
    sampler.bind(model)
    assert len(sampler) == 0 and sampler.next_time_s == 0.0
    sampler.sample(data, 5.0)
    assert len(sampler.frames()) == 1
    with pytest.raises(RuntimeError, match="bind"):
        record.FrameSampler().sample(data, 0.0)
    with pytest.raises(ValueError, match="rate_hz"):
        record.FrameSampler(rate_hz=0.0)
