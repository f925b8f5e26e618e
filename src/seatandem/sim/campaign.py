"""Monte Carlo campaigns: N missions with randomized parameters, on a process pool or Dask.

A campaign is a base scenario, a number of runs and a set of variations ``KEY=DIST``: KEY is a
dotted path into the scenario (``environment.current.speed_mps``, ``targets.0.north_m``, ``link.loss``), DIST
one of

    0.3                      a constant
    uniform(LOW, HIGH)       LOW < HIGH
    normal(MEAN, SIGMA)      SIGMA > 0
    lognormal(MU, SIGMA)     of the underlying normal, SIGMA > 0
    randint(LOW, HIGH)       integers LOW..HIGH inclusive
    choice(A, B, ...)        one of the values (numbers or words)

Run i draws its values from ``numpy.random.default_rng([campaign_seed, i])`` and runs the
mission with seed ``campaign_seed + i``: a run is reproducible on its own, whatever executes
it and in whatever order. Every variation is applied to the base scenario and validated before
any run starts (`validate_spec`: the keys, the ends of each bounded distribution, every run's
draws), so an unknown key or an impossible distribution fails at once.

Each finished run is written as one Parquet file ``runs/run_NNNNN.parquet``; a campaign started
again in the same directory skips the runs already there (the spec must match). A failed run is
recorded with its seed and error and does not stop the campaign.
"""

from __future__ import annotations

import concurrent.futures as cf
import copy
import hashlib
import json
import math
import os
import re
import time
import traceback
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import ConfigError, UserError

_DIST_RE = re.compile(r"^\s*([a-z_]+)\s*\((.*)\)\s*$")


@dataclass(frozen=True)
class Distribution:
    """A distribution to draw one scenario value from (see the module docstring)."""

    kind: str
    args: tuple = ()
    text: str = ""

    def sample(self, rng: np.random.Generator) -> Any:
        k, a = self.kind, self.args
        if k == "const":
            return a[0]
        if k == "uniform":
            return float(rng.uniform(a[0], a[1]))
        if k == "normal":
            return float(rng.normal(a[0], a[1]))
        if k == "lognormal":
            return float(rng.lognormal(a[0], a[1]))
        if k == "randint":
            return int(rng.integers(a[0], a[1] + 1))
        if k == "choice":
            return a[int(rng.integers(0, len(a)))]
        raise ConfigError(f"unknown distribution {k!r}")  # unreachable: parse() validates


def _number(text: str, where: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise ConfigError(f"{where}: {text!r} is not a number") from None
    if not math.isfinite(v):
        raise ConfigError(f"{where}: {text!r} is not a finite number")
    return v


def _literal(text: str) -> Any:
    t = text.strip().strip("'\"")
    try:
        v = float(t)
        if math.isfinite(v):
            return int(v) if re.fullmatch(r"[+-]?\d+", t) else v
    except ValueError:
        pass
    if t.lower() in ("true", "false"):
        return t.lower() == "true"
    return t


def parse_distribution(text: Any, where: str = "distribution") -> Distribution:
    """Parse ``uniform(0, 0.3)`` etc.; ConfigError with the reason for an impossible one."""
    if isinstance(text, (int, float)) and not isinstance(text, bool):
        return Distribution("const", (text,), str(text))
    s = str(text).strip()
    m = _DIST_RE.match(s)
    if not m:
        return Distribution("const", (_literal(s),), s)
    kind, inner = m.group(1), m.group(2)
    parts = [p.strip() for p in inner.split(",")] if inner.strip() else []
    if kind == "choice":
        if not parts:
            raise ConfigError(f"{where}: choice() needs at least one value")
        return Distribution("choice", tuple(_literal(p) for p in parts), s)
    arity = {"uniform": 2, "normal": 2, "lognormal": 2, "randint": 2}
    if kind not in arity:
        raise ConfigError(f"{where}: unknown distribution {kind!r} (use uniform, normal, lognormal, randint, choice)")
    if len(parts) != arity[kind]:
        raise ConfigError(f"{where}: {kind}() takes {arity[kind]} numbers, got {len(parts)}")
    a, b = (_number(p, where) for p in parts)
    if kind == "uniform" and not a < b:
        raise ConfigError(f"{where}: uniform(LOW, HIGH) needs LOW < HIGH, got {a:g} >= {b:g}")
    if kind in ("normal", "lognormal") and not b > 0:
        raise ConfigError(f"{where}: {kind}(MEAN, SIGMA) needs SIGMA > 0, got {b:g}")
    if kind == "randint":
        if a != int(a) or b != int(b) or a > b:
            raise ConfigError(f"{where}: randint(LOW, HIGH) needs integers LOW <= HIGH, got {a:g}, {b:g}")
        a, b = int(a), int(b)
    return Distribution(kind, (a, b), s)


def parse_vary(items: Iterable[str]) -> dict[str, Distribution]:
    """``KEY=DIST`` options -> {key: Distribution}."""
    out: dict[str, Distribution] = {}
    for item in items:
        if "=" not in item:
            raise ConfigError(f"--vary takes KEY=DIST (e.g. environment.current.speed_mps=uniform(0,0.3)), got {item!r}")
        key, dist = item.split("=", 1)
        key = key.strip()
        if not re.fullmatch(r"[A-Za-z_][\w]*(\.[\w]+)*", key):
            raise ConfigError(f"--vary: {key!r} is not a dotted scenario key")
        out[key] = parse_distribution(dist, f"--vary {key}")
    return out


def load_vary_file(path: str | os.PathLike) -> dict[str, Distribution]:
    """A YAML mapping {dotted.key: "uniform(0, 0.3)"} (or a number for a constant)."""
    import yaml

    p = Path(path)
    if not p.is_file():
        raise ConfigError(f"{p}: no such vary file")
    try:
        data = yaml.safe_load(p.read_text())
    except yaml.YAMLError as exc:
        raise ConfigError(f"{p}: not valid YAML ({exc})") from None
    if not isinstance(data, dict):
        raise ConfigError(f"{p}: expected a mapping of KEY: DIST")
    return {str(k): parse_distribution(v, f"{p}: {k}") for k, v in data.items()}


def set_path(tree: dict, key: str, value: Any) -> None:
    """Set a dotted key in a nested dict/list tree; a missing key is a ConfigError naming it."""
    parts = key.split(".")
    node: Any = tree
    for i, part in enumerate(parts):
        last = i == len(parts) - 1
        where = ".".join(parts[: i + 1])
        if isinstance(node, list):
            if not part.isdigit() or int(part) >= len(node):
                raise ConfigError(f"--vary {key}: {where!r} is not an index of a list of {len(node)}")
            if last:
                node[int(part)] = value
            else:
                node = node[int(part)]
        elif isinstance(node, dict):
            if part not in node:
                known = ", ".join(sorted(map(str, node))) or "(none)"
                raise ConfigError(f"--vary {key}: unknown scenario key {where!r} (known here: {known})")
            if last:
                node[part] = value
            else:
                node = node[part]
        else:
            raise ConfigError(f"--vary {key}: {'.'.join(parts[:i])!r} is a value, not a section")


# --------------------------------------------------------------------------- the campaign
@dataclass
class CampaignSpec:
    """What defines a campaign (and what a resumed campaign must match)."""

    scenario_name: str
    base: dict  # the base scenario as a plain dict
    runs: int
    vary: dict[str, Distribution] = field(default_factory=dict)
    seed: int = 0

    def __post_init__(self) -> None:
        if not (isinstance(self.runs, int) and self.runs > 0):
            raise ConfigError(f"--runs must be a positive integer, got {self.runs}")

    @property
    def digest(self) -> str:
        blob = json.dumps({"base": self.base, "runs": self.runs, "seed": self.seed,
                           "vary": {k: d.text for k, d in sorted(self.vary.items())}},
                          sort_keys=True, default=str)
        return hashlib.sha256(blob.encode()).hexdigest()[:16]

    def task(self, i: int) -> dict:
        """Run i: its seed, the sampled values and the full scenario dict."""
        rng = np.random.default_rng([self.seed, i])
        values = {k: d.sample(rng) for k, d in self.vary.items()}
        scen = copy.deepcopy(self.base)
        for k, v in values.items():
            set_path(scen, k, v)
        return {"run": i, "seed": self.seed + i, "values": values, "scenario": scen}


def _extremes(d: Distribution) -> list[tuple[str, Any]]:
    """The values at the ends of a bounded distribution's support, with a label each."""
    k, a = d.kind, d.args
    if k == "const":
        return [("value", a[0])]
    if k == "uniform":  # draws lie in [LOW, HIGH)
        return [("low end", a[0]), ("high end", float(np.nextafter(a[1], a[0])))]
    if k == "randint":
        return [("low end", a[0]), ("high end", a[1])]
    if k == "choice":
        return [("choice", v) for v in a]
    return []  # normal, lognormal: unbounded; their draws are checked below


def _key_path(key: str) -> str:
    """``targets.0.north_m`` -> ``scenario.targets[0].north_m`` (the path a scenario error names)."""
    return "scenario" + "".join(f"[{p}]" if p.isdigit() else f".{p}" for p in key.split("."))


def validate_spec(spec: CampaignSpec, validate: Callable[[dict], Any]) -> None:
    """Check the whole campaign before any run: keys, distribution supports and every run's draws.

    1. every key exists in the base scenario (a ConfigError naming the unknown part);
    2. a bounded distribution (constant, uniform, randint, choice) whose support leaves the key's
       valid range is impossible whatever the draws (e.g. ``link.loss=uniform(0, 1.5)``): each end
       is applied alone to the base scenario, and an error on that very key is reported;
    3. every run's draws, applied together, make a valid scenario (the cross-key checks too).
    """
    for k in spec.vary:
        set_path(copy.deepcopy(spec.base), k, 0)  # unknown keys fail here, with their path
    for k, d in spec.vary.items():
        for label, value in _extremes(d):
            scen = copy.deepcopy(spec.base)
            set_path(scen, k, value)
            try:
                validate(scen)
            except UserError as exc:
                if str(exc).startswith(_key_path(k)):
                    raise ConfigError(f"--vary {k}={d.text}: {label} {value!r} is not a valid value: {exc}") from None
    for i in range(spec.runs):
        t = spec.task(i)
        try:
            validate(t["scenario"])
        except UserError as exc:
            vals = ", ".join(f"{k}={v!r}" for k, v in t["values"].items())
            raise ConfigError(f"--vary: run {i} draws {vals}, not a valid scenario: {exc}") from None


def default_mission_runner(scenario: dict, seed: int) -> dict:
    """Run one mission without MCAP log, recorded series or figures (the campaign fast path).

    Returns the mission's summary plus ``closest_approach_m``, the distance from the target to
    the AUV's planned coverage path (for detection probability against range).
    """
    from .runner import run_mission
    from .scenario import parse_scenario

    sc = parse_scenario(scenario)
    summary = dict(run_mission(sc, seed, log=None, record=False).summary)
    summary.setdefault("closest_approach_m", closest_approach(scenario))
    cur = scenario.get("environment", {}).get("current", {})
    summary.setdefault("current_speed_mps", cur.get("speed_mps", float("nan")))
    return summary


def closest_approach(scenario: dict) -> float:
    """Distance [m] from the first target to the AUV's coverage polyline (waypoints), NaN if unknown."""
    try:
        tgt = scenario["targets"][0]
        p = np.array([tgt["north_m"], tgt["east_m"]], dtype=float)
        wps = np.asarray(scenario["auv"]["coverage"]["waypoints"], dtype=float)[:, :2]
    except (KeyError, IndexError, TypeError, ValueError):
        return float("nan")
    if len(wps) < 2:
        return float(np.linalg.norm(wps[0] - p)) if len(wps) else float("nan")
    a, b = wps[:-1], wps[1:]
    ab = b - a
    w = np.clip(np.einsum("ij,ij->i", p - a, ab) / np.maximum(np.einsum("ij,ij->i", ab, ab), 1e-12), 0, 1)
    return float(np.min(np.linalg.norm(a + w[:, None] * ab - p, axis=1)))


def run_task(task: dict, runner: Callable[[dict, int], dict] | None = None) -> dict:
    """Run one campaign task and return its flat result row; never raises for a failed mission."""
    runner = runner or default_mission_runner
    row: dict[str, Any] = {"run": task["run"], "seed": task["seed"]}
    for k, v in task["values"].items():
        row[f"vary.{k}"] = v
    t0 = time.perf_counter()
    try:
        summary = runner(task["scenario"], task["seed"])
        row["error"] = ""
        for k, v in summary.items():
            if isinstance(v, np.generic):
                v = v.item()
            if isinstance(v, (list, tuple, np.ndarray)):
                v = v.tolist() if isinstance(v, np.ndarray) else v
                if all(_is_scalar(x) for x in v):
                    for j, x in enumerate(v):
                        row[f"{k}.{j}"] = x.item() if isinstance(x, np.generic) else x
                else:  # nested or mixed (e.g. transitions [[t, "FROM", "TO"], ...]): one JSON column
                    row[k] = json.dumps(v, default=_json_default)
            elif isinstance(v, dict):
                continue
            else:
                row[k] = v
    except Exception as exc:  # a failed run is recorded, the campaign goes on
        row["error"] = f"{type(exc).__name__}: {exc}"
        row["traceback"] = traceback.format_exc(limit=5)
    row["run_wall_time_s"] = time.perf_counter() - t0
    return row


def _is_scalar(x: Any) -> bool:
    return x is None or isinstance(x, (bool, int, float, str, np.generic))


def _json_default(x: Any) -> Any:
    if isinstance(x, np.generic):
        return x.item()
    if isinstance(x, np.ndarray):
        return x.tolist()
    return str(x)


def _write_row(runs_dir: Path, row: dict) -> None:
    import pyarrow as pa
    import pyarrow.parquet as pq

    clean = {}
    for k, v in row.items():
        if isinstance(v, (np.generic,)):
            v = v.item()
        clean[k] = [v]
    table = pa.table(clean)
    path = runs_dir / f"run_{row['run']:05d}.parquet"
    tmp = path.with_suffix(".parquet.part")
    pq.write_table(table, tmp)
    os.replace(tmp, path)


def finished_runs(runs_dir: Path) -> set[int]:
    out = set()
    for p in runs_dir.glob("run_*.parquet"):
        m = re.fullmatch(r"run_(\d+)\.parquet", p.name)
        if m:
            out.add(int(m.group(1)))
    return out


def read_results(out_dir: str | os.PathLike):
    """All finished runs of a campaign directory as a pandas-free list of dict rows, by run."""
    import pyarrow.parquet as pq

    runs_dir = Path(out_dir) / "runs"
    rows = []
    for p in sorted(runs_dir.glob("run_*.parquet")):
        t = pq.read_table(p)
        rows.append({c: t.column(c)[0].as_py() for c in t.column_names})
    return sorted(rows, key=lambda r: r["run"])


@dataclass
class CampaignResult:
    out_dir: Path
    rows: list[dict]
    ran: int
    skipped: int
    wall_time_s: float

    @property
    def runs_per_min(self) -> float:
        return 60.0 * self.ran / self.wall_time_s if self.wall_time_s > 0 and self.ran else float("nan")


def run_campaign(spec: CampaignSpec, out_dir: str | os.PathLike, *, workers: int | None = None,
                 scheduler: str | None = None, runner: Callable[[dict, int], dict] | None = None,
                 progress: bool = True, validate: Callable[[dict], Any] | None = None) -> CampaignResult:
    """Run the campaign's missing runs into ``out_dir``; one code path for processes and Dask.

    ``workers``: processes on this machine (default: the CPU count); ``scheduler``: the address
    of a Dask distributed scheduler (``tcp://host:8786``) instead. ``runner(scenario, seed) ->
    summary`` defaults to the mission runner without log or figures.
    """
    from tqdm import tqdm

    if validate is not None:
        validate_spec(spec, validate)
    client = _connect(scheduler) if scheduler else None  # before anything is written
    out = Path(out_dir)
    runs_dir = out / "runs"
    runs_dir.mkdir(parents=True, exist_ok=True)
    spec_path = out / "campaign.json"
    meta = {"digest": spec.digest, "scenario": spec.scenario_name, "runs": spec.runs, "seed": spec.seed,
            "vary": {k: d.text for k, d in spec.vary.items()}, "base": spec.base}
    if spec_path.exists():
        try:
            old = json.loads(spec_path.read_text())
        except (OSError, ValueError):
            old = {}
        if old.get("digest") != spec.digest:
            raise ConfigError(f"{out}: holds a different campaign (scenario, runs, seed or --vary differ); "
                              "use another --out directory")
    else:
        tmp = spec_path.with_suffix(".json.part")
        tmp.write_text(json.dumps(meta, indent=2, default=str))
        os.replace(tmp, spec_path)

    done = finished_runs(runs_dir)
    todo = [i for i in range(spec.runs) if i not in done]
    t0 = time.perf_counter()
    bar = tqdm(total=spec.runs, initial=spec.runs - len(todo), desc="campaign", unit="run",
               disable=not progress, dynamic_ncols=True)
    failures = 0
    try:
        for row in _execute([spec.task(i) for i in todo], runner, workers, client):
            _write_row(runs_dir, row)
            failures += bool(row.get("error"))
            bar.set_postfix(failed=failures)
            bar.update(1)
    finally:
        bar.close()
        if client is not None:
            client.close()
    wall = time.perf_counter() - t0
    return CampaignResult(out, read_results(out), ran=len(todo), skipped=spec.runs - len(todo), wall_time_s=wall)


def _watch_parent(parent_pid: int, period_s: float = 0.5) -> None:
    """Pool-worker initializer: exit when the campaign process is gone.

    A worker of a ProcessPoolExecutor outlives a parent that dies without cleaning up (SIGKILL,
    the OOM killer): it finishes its run for nothing (the parent writes the results) and then
    waits on its call queue forever. A daemon thread checks the parent pid twice a second and
    ends the worker; its unfinished run is run again when the campaign is resumed.
    """
    import threading

    def watch() -> None:
        while True:
            time.sleep(period_s)
            if os.getppid() != parent_pid:
                os._exit(3)

    threading.Thread(target=watch, name="campaign-parent-watch", daemon=True).start()


def _connect(scheduler: str):
    """A Dask client of the scheduler at ``scheduler`` (tcp://host:port); UserError if unreachable."""
    from distributed import Client

    try:
        return Client(scheduler, timeout="10s")
    except (OSError, TimeoutError, ValueError) as exc:
        raise UserError(f"--scheduler {scheduler}: cannot reach the Dask scheduler ({exc})") from None


def _execute(tasks: list[dict], runner, workers: int | None, client=None):
    """Yield result rows as runs finish, from a process pool or a Dask cluster (``client``)."""
    if not tasks:
        return
    if client is not None:
        from distributed import as_completed

        futures = client.map(run_task, tasks, runner=runner, pure=False)
        for fut in as_completed(futures):
            yield fut.result()
        return
    n = workers or os.cpu_count() or 1
    if n <= 1:
        for t in tasks:
            yield run_task(t, runner)
        return
    import multiprocessing as mp

    ctx = mp.get_context("spawn")  # numba and threads do not survive fork well
    with cf.ProcessPoolExecutor(max_workers=n, mp_context=ctx, initializer=_watch_parent,
                                initargs=(os.getpid(),)) as pool:
        futures = [pool.submit(run_task, t, runner) for t in tasks]
        try:
            for fut in cf.as_completed(futures):
                yield fut.result()
        except BaseException:
            for f in futures:
                f.cancel()
            raise
