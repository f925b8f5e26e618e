"""Model coefficients and transfer functions from logs (paper Sections 2.2-2.3, Table 4, Figs 3, 5).

- `transfer`: transfer function + dead time by output error (Eqs 10, 12), NRMSE fit, 95 % intervals.
- `hull`: X_u, X_udot, X_|u|u, N_r, N_rdot, N_|r|r by output error, identifiability, the SI comparison.
- `logs`: the simulate-usv CSV and MCAP logs, checked for estimation.
- `fieldtest`: realistic synthetic field-test logs.
- `params_io`: the estimated model as YAML (`load_usv_params`, `load_waterjet_params`).
"""

from .fieldtest import FieldTestConfig, make_fieldtest_log, write_log_csv
from .hull import HullFit, estimate_hull, fossen_to_paper, paper_to_fossen, predict_velocities, validation_fit
from .logs import UsvLog, read_csv_log, read_log, read_mcap_log
from .params_io import load_usv_params, load_waterjet_params, write_usv_params_yaml, write_waterjet_params_yaml
from .transfer import TfFit, identify_tf, nrmse_fit

__all__ = ["FieldTestConfig", "make_fieldtest_log", "write_log_csv", "HullFit", "estimate_hull",
           "fossen_to_paper", "paper_to_fossen", "predict_velocities", "validation_fit", "UsvLog",
           "read_csv_log", "read_log", "read_mcap_log", "load_usv_params", "load_waterjet_params",
           "write_usv_params_yaml", "write_waterjet_params_yaml", "TfFit", "identify_tf", "nrmse_fit"]
