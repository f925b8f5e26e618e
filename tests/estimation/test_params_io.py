"""The estimated model as YAML a scenario can load (estimation.params_io)."""

from __future__ import annotations

import pytest

from seatandem.errors import ConfigError
from seatandem.estimation.params_io import (load_usv_params, load_waterjet_params, usv_params_yaml,
                                            write_usv_params_yaml, write_waterjet_params_yaml)
from seatandem.vehicles.usv import UsvParams


def test_usv_yaml_round_trip(tmp_path):
    est = UsvParams.paper().with_(X_u=-12.0, X_uu=-300.0, N_rdot=0.0)
    p = tmp_path / "usv.yaml"
    write_usv_params_yaml(est, p, header="test")
    back = load_usv_params(p)
    assert back == est
    assert back.I_z == pytest.approx(11284.608, abs=0.01)  # Eq 5 still derived, not typed in


def test_usv_yaml_rejects_unknown_keys_bad_values_and_wrong_signs(tmp_path):
    p = tmp_path / "u.yaml"
    p.write_text("m: 3500\nX_uuu: -1\n")
    with pytest.raises(ConfigError, match="unknown key 'X_uuu'"):
        load_usv_params(p)
    p.write_text("X_uu: fast\n")
    with pytest.raises(ConfigError, match="X_uu must be a finite number"):
        load_usv_params(p)
    p.write_text("N_rr: 3459.6\n")  # the paper's printed sign is not Fossen's: refused, named
    with pytest.raises(ConfigError, match="N_rr must be <= 0"):
        load_usv_params(p)
    p.write_text("- 1\n- 2\n")
    with pytest.raises(ConfigError, match="mapping"):
        load_usv_params(p)


def test_yaml_text_documents_the_sign_mapping():
    text = usv_params_yaml(UsvParams.paper())
    assert "Fossen" in text and "X_uu = -X_|u|u" in text


def test_waterjet_yaml_round_trip(tmp_path):
    p = tmp_path / "wj.yaml"
    write_waterjet_params_yaml({"rpm_num": [0.3, 2.8, 1.9], "rpm_den": [3.5, 1.9], "nozzle_tau_s": 0.11,
                                "nozzle_delay_s": 0.26}, p)
    wj = load_waterjet_params(p)
    assert wj.rpm_num == (0.3, 2.8, 1.9) and wj.nozzle_delay_s == 0.26
    p.write_text("rpm_num: [1, 2]\n")
    with pytest.raises(ConfigError, match="rpm_num must be a list of 3"):
        load_waterjet_params(p)
