"""The installed package finds its data (wheel: inside the package; source tree: repo root)."""

from pathlib import Path

import mjroll
from mjroll import cycles, resources


def test_cycle_data_present():
    d = resources.data_dir("cycles")
    for name in ("SOURCES.md", "nedc_modal_table.csv", "ftp75.csv", "udds.csv", "hwfet.csv",
                 "us06.csv", "wltc_class3b.csv"):
        assert (d / name).is_file(), name
    assert resources.data_dir("mjcf").is_dir()


def test_data_lives_with_the_installed_package():
    pkg = Path(mjroll.__file__).resolve().parent
    d = resources.data_dir("cycles")
    if (pkg / "_data").is_dir():  # a wheel install: nothing may come from a source checkout
        assert pkg in d.parents
    else:  # editable / source tree: the repository's top-level folder
        assert d == pkg.parent.parent / "cycles"
    # and every built-in cycle loads from there
    for name in cycles.BUILTIN_CYCLES:
        assert cycles.load_cycle(name).duration_s > 0


def test_code_fingerprint_is_stable_across_processes_and_keys_the_sweep():
    import subprocess
    import sys

    from mjroll import sweep

    fp = resources.code_fingerprint()
    assert len(fp) == 64 and int(fp, 16) >= 0
    other = subprocess.run([sys.executable, "-c", "from mjroll import resources; "
                            "print(resources.code_fingerprint())"],
                           capture_output=True, text=True, check=True).stdout.strip()
    assert other == fp
    assert sweep.BUILD.endswith(fp[:16])
    inputs = {"model": "halfcar", "tyre_model": "ebm", "toe_front_deg": 0.0,
              "toe_rear_deg": 0.0, "camber_front_deg": 0.0, "camber_rear_deg": 0.0}
    fps = dict(cycle_fp={"name": "nedc", "sha256": "0"}, vehicle_fp="builtin:0")
    assert sweep.run_key(inputs, **fps) == sweep.run_key(inputs, version=sweep.BUILD, **fps)
    assert sweep.run_key(inputs, **fps) != sweep.run_key(inputs, version=mjroll.__version__,
                                                         **fps)
