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
