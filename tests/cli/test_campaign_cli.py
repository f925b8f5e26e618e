"""`seatandem campaign` bad input (issue 10, Must show): an unknown --vary key or an impossible
distribution is a user error (exit code 2) with one line naming the key, before any run starts and
before anything is written."""

from __future__ import annotations

import subprocess
import sys

import pytest

from seatandem.cli import main

BAD_VARY = [
    # (the --vary option, the key the error must name, what else it must say)
    ("environment.curent.speed_mps=uniform(0, 0.3)", "environment.curent", "unknown scenario key"),
    ("currents.speed_mps=0.1", "currents", "unknown scenario key"),
    ("targets.5.north_m=uniform(20, 30)", "targets.5", "not an index"),
    ("environment.current.speed_mps=uniform(0.3, 0.1)", "environment.current.speed_mps", "LOW < HIGH"),
    ("environment.current.speed_mps=uniform(-0.2, 0.1)", "environment.current.speed_mps", "must be >= 0"),
    ("environment.current.speed_mps=normal(0.1, 0)", "environment.current.speed_mps", "SIGMA > 0"),
    ("link.loss=-0.1", "link.loss", "must be >= 0"),
    ("link.loss=1.5", "link.loss", "must be < 1"),
    ("link.loss=uniform(0.5, 1.2)", "link.loss", "must be < 1"),  # some draws > 1: impossible as a whole
    ("link.loss=choice(0, 0.2, 2)", "link.loss", "must be < 1"),
    ("link.loss=normal(0.05, 0.1)", "link.loss", "must be >= 0"),  # a run of the campaign draws < 0
    ("link.loss=beta(1, 2)", "link.loss", "unknown distribution"),
    ("link.loss=uniform(0, x)", "link.loss", "not a number"),
    ("link.loss", "link.loss", "KEY=DIST"),
    ("auv.guidance_law=choice(proportional, magic)", "auv.guidance_law", "must be one of"),
]


@pytest.fixture
def no_run(monkeypatch):
    """Fail the test if the campaign gets as far as executing a run."""
    import seatandem.sim.campaign as campaign

    started = []

    def execute(tasks, *args, **kwargs):
        started.append(len(tasks))
        raise AssertionError("a run was started")
        yield  # pragma: no cover

    monkeypatch.setattr(campaign, "_execute", execute)
    monkeypatch.setattr(campaign, "run_task", lambda *a, **k: started.append(1))
    return started


def _check_one_line_error(err: str, *needles: str) -> str:
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    line = lines[0]
    assert line.startswith("seatandem: error: ")
    for n in needles:
        assert n in line, (n, line)
    return line


@pytest.mark.parametrize("vary,key,why", BAD_VARY, ids=[v for v, _, _ in BAD_VARY])
def test_bad_vary_is_exit_2_naming_the_key_before_any_run(vary, key, why, tmp_path, capsys, no_run):
    out = tmp_path / "out"
    rc = main(["campaign", "pyhajarvi", "--runs", "20", "--workers", "2", "--out", str(out), "--vary", vary,
               "--vary", "environment.wind.speed_mps=uniform(0, 8)"])  # a valid variation beside it
    cap = capsys.readouterr()
    assert rc == 2
    _check_one_line_error(cap.err, key, why)
    assert cap.out == ""
    assert not out.exists()  # nothing written, not even the directory
    assert no_run == []


def test_bad_vary_file_names_the_key(tmp_path, capsys, no_run):
    f = tmp_path / "vary.yaml"
    f.write_text("environment.current.speed_mps: uniform(0, 0.2)\nlink.los: uniform(0, 0.2)\n")
    out = tmp_path / "out"
    rc = main(["campaign", "pyhajarvi", "--runs", "5", "--out", str(out), "--vary-file", str(f)])
    cap = capsys.readouterr()
    assert rc == 2
    _check_one_line_error(cap.err, "link.los", "unknown scenario key")
    assert not out.exists() and no_run == []


def test_bad_vary_through_the_real_command(tmp_path):
    out = tmp_path / "out"
    out.mkdir()  # an existing, empty --out stays empty
    p = subprocess.run([sys.executable, "-m", "seatandem", "campaign", "pyhajarvi", "--runs", "3", "--out", str(out),
                        "--vary", "link.loss=uniform(0, 1.5)"], capture_output=True, text=True, timeout=120)
    assert p.returncode == 2, p.stderr
    _check_one_line_error(p.stderr, "link.loss", "uniform(0, 1.5)", "must be < 1")
    assert p.stdout == ""
    assert list(out.iterdir()) == []


def test_unreachable_scheduler_is_a_user_error_before_anything_is_written(tmp_path, capsys, no_run):
    import socket

    with socket.socket() as s:  # a loopback port nobody listens on
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    out = tmp_path / "out"
    rc = main(["campaign", "pyhajarvi", "--runs", "2", "--out", str(out), "--scheduler", f"tcp://127.0.0.1:{port}"])
    cap = capsys.readouterr()
    assert rc == 2
    _check_one_line_error(cap.err, "--scheduler")
    assert not out.exists() and no_run == []
