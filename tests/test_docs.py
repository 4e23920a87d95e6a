"""The docs speak of the project alone and cite what the repository holds; the README's
layout is the tree's; data copied into the docs is the code's."""

import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
# how the project came to be is not the docs' subject: issue numbers, roles, sessions
PROCESS = re.compile(r"issues? \d|issue-\d|shared/reference|/work/|\bthe lead\b|lead's|"
                     r"\bhelper|\bsessions?\b|\btoday's\b|\bthis round\b", re.I)


@pytest.mark.parametrize("page", PAGES, ids=lambda p: p.name)
def test_pages_speak_of_the_project_alone(page):
    hits = [f"{page.name}:{i}: {line.strip()[:80]}"
            for i, line in enumerate(page.read_text(encoding="utf-8").splitlines(), 1)
            if PROCESS.search(line)]
    assert not hits, hits


def test_help_texts_speak_of_the_project_alone():
    out = subprocess.run([sys.executable, "-c", (
        "from mjroll.cli import build_parser\n"
        "import argparse\n"
        "def walk(p):\n"
        "    print(p.format_help())\n"
        "    for a in p._actions:\n"
        "        if isinstance(a, argparse._SubParsersAction):\n"
        "            for s in a.choices.values(): walk(s)\n"
        "walk(build_parser())\n")], capture_output=True, text=True, check=True).stdout
    assert "usage: mjroll run" in out
    # the viewer's command names this machine's environment (wherever it was made)
    out = out.replace(str(Path(sys.executable).parent), "VENV/bin")
    assert not PROCESS.search(out), PROCESS.search(out).group(0)
    for path in (ROOT / "src" / "mjroll" / "cli").glob("*.py"):
        assert not PROCESS.search(path.read_text()), path.name


def test_links_between_pages_resolve():
    for page in PAGES:
        for target in re.findall(r"\]\(([^)#\s]+\.(?:md|png))\)", page.read_text()):
            if "://" not in target:
                assert (page.parent / target).is_file(), (page.name, target)


def test_readme_layout_names_every_module():
    text = (ROOT / "README.md").read_text()
    layout = text[text.index("## Layout"):text.index("## Dependencies")]
    pkg = ROOT / "src" / "mjroll"
    names = {p.stem for p in pkg.glob("*.py") if not p.stem.startswith("_")}
    names |= {p.name for p in pkg.iterdir() if p.is_dir() and (p / "__init__.py").exists()}
    missing = sorted(n for n in names if f"`{n}" not in layout and n != "cli")
    assert not missing, missing
    assert "mjroll.cli" in layout


def test_the_copied_hardpoint_tables_are_the_codes():
    from mjroll.multibody import hardpoints as hp

    text = (ROOT / "docs" / "references.md").read_text()
    front = text[text.index("Front, McPherson"):text.index("Rear, double wishbone")]
    rear = text[text.index("Rear, double wishbone"):]
    for table, points in ((front, hp.E90_FRONT), (rear, hp.E90_REAR)):
        rows = re.findall(r"^\| ([A-Z_ =]+?) \|[^|]*\| ([-\d.]+) \| ([-\d.]+) \| ([-\d.]+) \|",
                          table, flags=re.M)
        assert len(rows) >= 8
        for names, *xyz in rows:
            for name in names.split(" = "):
                assert tuple(float(v) for v in xyz) == points[name], name
