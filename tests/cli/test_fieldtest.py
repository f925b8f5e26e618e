"""`seatandem fieldtest usv` (issue 9): a synthetic field-test log in the simulate-usv CSV format."""

from __future__ import annotations

import json
import subprocess
import sys

from seatandem.cli import main
from seatandem.estimation.logs import USV_LOG_COLUMNS, read_csv_log


def run(capsys, *argv):
    rc = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return rc, out, err


def test_help():
    r = subprocess.run([sys.executable, "-m", "seatandem", "fieldtest", "usv", "--help"], capture_output=True, text=True)
    assert r.returncode == 0 and "--minutes" in r.stdout and "--seed" in r.stdout


def test_writes_a_readable_log(capsys, tmp_path):
    p = tmp_path / "ft.csv"
    rc, text, _ = run(capsys, "fieldtest", "usv", "--minutes", "1.5", "--seed", "3", "--out", p, "--json", "--truth")
    assert rc == 0
    d = json.loads(text)
    assert d["rows"] == 901 and d["rate_hz"] == 10.0 and d["wind_mps"] == 3.7  # Section 4.3 default
    log = read_csv_log(p)
    assert log.n == 901 and abs(log.dt - 0.1) < 1e-9
    assert set(USV_LOG_COLUMNS) <= set(log.columns()) and "u_true" in log.extra
    # Same seed, same log; the file is complete CSV.
    p2 = tmp_path / "ft2.csv"
    run(capsys, "fieldtest", "usv", "--minutes", "1.5", "--seed", "3", "--out", p2, "--truth")
    assert p.read_text() == p2.read_text()


def test_bad_options_exit_2_and_write_nothing(capsys, tmp_path):
    p = tmp_path / "x.csv"
    rc, _, err = run(capsys, "fieldtest", "usv", "--rate", "3", "--out", p)
    assert rc == 2 and "rate_hz must divide" in err and not p.exists()
    rc, _, err = run(capsys, "fieldtest", "usv", "--calm", "--wind", "3,200", "--out", p)
    assert rc == 2 and "--calm excludes" in err and not p.exists()
    rc, _, err = run(capsys, "fieldtest", "usv", "--current", "fast", "--out", p)
    assert rc == 2 and "--current" in err and not p.exists()
