"""Atomic output: a file appears whole or not at all, with the usual permissions."""

import os

import pytest

from mjroll import output


def test_outputs_get_the_usual_permissions(tmp_path):
    out = tmp_path / "s.json"
    output.write_json(out, {"a": 1})
    umask = os.umask(0)
    os.umask(umask)
    assert (out.stat().st_mode & 0o777) == (0o666 & ~umask)


def test_failed_write_leaves_nothing_and_keeps_the_old_file(tmp_path):
    out = tmp_path / "summary.json"
    output.write_json(out, {"old": True})
    with pytest.raises(KeyboardInterrupt):
        with output.atomic_path(out) as tmp:
            tmp.write_text('{"half": ')   # a crash or Ctrl-C in the middle of writing
            raise KeyboardInterrupt
    assert out.read_text() == '{\n  "old": true\n}\n'
    assert sorted(p.name for p in tmp_path.iterdir()) == ["summary.json"]
