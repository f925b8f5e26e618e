"""io.atomic: all-or-nothing outputs with the usual file mode."""

from __future__ import annotations

import os
import stat

import pytest

from seatandem.io.atomic import atomic_file


def test_atomic_file_has_the_umask_mode_and_no_partial_file(tmp_path):
    umask = os.umask(0)
    os.umask(umask)
    with atomic_file(tmp_path / "a.txt") as f:
        f.write("x")
    assert stat.S_IMODE((tmp_path / "a.txt").stat().st_mode) == 0o666 & ~umask
    with pytest.raises(RuntimeError):
        with atomic_file(tmp_path / "b.txt") as f:
            f.write("half")
            raise RuntimeError("boom")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.txt"]
