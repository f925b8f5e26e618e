"""The campaign report: success rate with its confidence interval, detection probability
against range, target-error and time-to-target distributions, cross-track error against
current speed; figures (matplotlib, Agg) and one HTML page.

Statistics:
- success: a run that ends with its scenario's expected outcome (`expect.outcome`, target_reached
  for the default); the success rate with the Wilson score interval (Wilson 1927; Brown, Cai & DasGupta 2001,
  "Interval Estimation for a Binomial Proportion", Stat. Sci. 16(2)), 95 % by default;
- detection probability binned by the AUV path's closest approach to the target, each bin
  with its Wilson interval.
"""

from __future__ import annotations

import html
import math
from pathlib import Path

import numpy as np

Z95 = 1.959963984540054


def wilson_interval(k: int, n: int, z: float = Z95) -> tuple[float, float]:
    """Wilson score interval for k successes in n trials (0, 1 for n = 0)."""
    if n <= 0:
        return 0.0, 1.0
    p = k / n
    den = 1.0 + z * z / n
    centre = (p + z * z / (2 * n)) / den
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / den
    # exact ends for 0 and n successes (centre - half and centre + half are 0 and 1 there, up to
    # rounding, which could leave the point estimate a hair outside its own interval)
    lo = 0.0 if k <= 0 else max(0.0, centre - half)
    hi = 1.0 if k >= n else min(1.0, centre + half)
    return min(lo, p), max(hi, p)


def _col(rows: list[dict], key: str) -> np.ndarray:
    return np.array([r.get(key) if r.get(key) is not None else np.nan for r in rows], dtype=float)


def campaign_stats(rows: list[dict]) -> dict:
    """Summary statistics of a campaign's result rows (JSON-ready)."""
    n = len(rows)
    ok_rows = [r for r in rows if not r.get("error")]
    failed = [{"run": r["run"], "seed": r["seed"], "error": r["error"]} for r in rows if r.get("error")]
    # success: the scenario's expected outcome (no_target for a no-target scenario), else target_reached
    success = sum(1 for r in ok_rows if r.get("outcome") == (r.get("expected_outcome") or "target_reached"))
    lo, hi = wilson_interval(success, n)
    detected = sum(1 for r in ok_rows if r.get("target_detected"))
    err = _col(ok_rows, "target_error_m")
    arr = _col(ok_rows, "usv_arrival_time_s")
    outcomes: dict[str, int] = {}
    for r in ok_rows:
        outcomes[str(r.get("outcome"))] = outcomes.get(str(r.get("outcome")), 0) + 1

    def q(a: np.ndarray) -> dict:
        a = a[np.isfinite(a)]
        if not a.size:
            return {"n": 0}
        return {"n": int(a.size), "median": float(np.median(a)), "p05": float(np.percentile(a, 5)),
                "p95": float(np.percentile(a, 95)), "max": float(np.max(a))}

    return {
        "runs": n,
        "failed_runs": len(failed),
        "failures": failed,
        "outcomes": outcomes,
        "success_rate": success / n if n else float("nan"),
        "success_ci95": [lo, hi],
        "detection_rate": detected / n if n else float("nan"),
        "detection_ci95": list(wilson_interval(detected, n)),
        "target_error_m": q(err),
        "usv_arrival_time_s": q(arr),
    }


def _closest_approach(rows: list[dict]) -> np.ndarray:
    return _col(rows, "closest_approach_m")


def write_campaign_report(rows: list[dict], out_dir: str | Path, title: str = "seatandem campaign",
                          extra: dict | None = None) -> Path:
    """Write the figures and ``report.html`` into out_dir; returns the page's path."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    stats = campaign_stats(rows)
    ok = [r for r in rows if not r.get("error")]
    figs: list[tuple[str, str]] = []

    # detection probability against range (closest approach of the AUV path to the target)
    ca = _closest_approach(ok)
    det = np.array([bool(r.get("target_detected")) for r in ok])
    fig, ax = plt.subplots(figsize=(6, 4))
    if np.isfinite(ca).any():
        edges = np.linspace(0.0, max(12.0, float(np.nanmax(ca)) + 1e-9), 9)
        centres, p, lo, hi = [], [], [], []
        for a, b in zip(edges[:-1], edges[1:]):
            m = (ca >= a) & (ca < b)
            if m.sum():
                k, n = int(det[m].sum()), int(m.sum())
                c = wilson_interval(k, n)
                centres.append(0.5 * (a + b))
                p.append(k / n)
                lo.append(max(0.0, k / n - c[0]))  # never negative (matplotlib refuses it)
                hi.append(max(0.0, c[1] - k / n))
        ax.errorbar(centres, p, yerr=[lo, hi], fmt="o-", capsize=3)
        ax.axvline(10.0, color="grey", ls=":", label="sonar range 10 m")
        ax.legend()
    ax.set_xlabel("closest approach of the AUV path to the target [m]")
    ax.set_ylabel("detection probability")
    ax.set_ylim(-0.05, 1.05)
    ax.grid(True, alpha=0.3)
    figs.append(("detection_vs_range.png", "Detection probability against range (Wilson 95 % intervals)"))
    fig.savefig(out / figs[-1][0], dpi=110, bbox_inches="tight")
    plt.close(fig)

    for key, label, name in (("target_error_m", "target localisation error [m]", "target_error_hist.png"),
                             ("usv_arrival_time_s", "time to target (USV arrival) [s]", "time_to_target_hist.png")):
        v = _col(ok, key)
        v = v[np.isfinite(v)]
        fig, ax = plt.subplots(figsize=(6, 4))
        if v.size:
            ax.hist(v, bins=min(30, max(5, v.size // 5)), color="tab:blue", alpha=0.8)
            ax.axvline(np.median(v), color="k", ls="--", label=f"median {np.median(v):.2f}")
            ax.legend()
        ax.set_xlabel(label)
        ax.set_ylabel("runs")
        ax.grid(True, alpha=0.3)
        figs.append((name, label.capitalize() + " distribution"))
        fig.savefig(out / name, dpi=110, bbox_inches="tight")
        plt.close(fig)

    cur_key = next((k for k in (ok[0] if ok else {}) if k.startswith("vary.") and "current" in k and "speed" in k),
                   "current_speed_mps")
    cs = _col(ok, cur_key)
    fig, ax = plt.subplots(figsize=(6, 4))
    for key, lab in (("usv_cte_rms_m", "USV"), ("auv_cte_rms_m", "AUV")):
        c = _col(ok, key)
        m = np.isfinite(cs) & np.isfinite(c)
        if m.any():
            ax.scatter(cs[m], c[m], s=12, label=lab, alpha=0.7)
    ax.set_xlabel("current speed [m/s]")
    ax.set_ylabel("cross-track error RMS [m]")
    ax.grid(True, alpha=0.3)
    if ax.get_legend_handles_labels()[0]:
        ax.legend()
    figs.append(("cte_vs_current.png", "Cross-track error against current speed"))
    fig.savefig(out / figs[-1][0], dpi=110, bbox_inches="tight")
    plt.close(fig)

    lo, hi = stats["success_ci95"]
    rows_html = "".join(
        f"<tr><td>{html.escape(str(k))}</td><td>{html.escape(_fmt(v))}</td></tr>"
        for k, v in {**(extra or {}), "runs": stats["runs"], "failed runs": stats["failed_runs"],
                     "outcomes": stats["outcomes"],
                     "success rate": f"{stats['success_rate']:.3f} (95 % CI {lo:.3f} - {hi:.3f})",
                     "detection rate": f"{stats['detection_rate']:.3f}",
                     "target error [m]": stats["target_error_m"],
                     "time to target [s]": stats["usv_arrival_time_s"]}.items())
    fail_html = "".join(f"<li>run {f['run']} (seed {f['seed']}): {html.escape(f['error'])}</li>"
                        for f in stats["failures"]) or "<li>none</li>"
    img_html = "".join(f'<figure><img src="{n}" alt="{html.escape(c)}"><figcaption>{html.escape(c)}</figcaption></figure>'
                       for n, c in figs)
    page = f"""<!doctype html><html><head><meta charset="utf-8"><title>{html.escape(title)}</title>
<style>body{{font-family:sans-serif;max-width:1100px;margin:auto}}table{{border-collapse:collapse}}
td{{border:1px solid #ccc;padding:3px 8px}}figure{{display:inline-block;margin:8px}}img{{max-width:520px}}</style>
</head><body><h1>{html.escape(title)}</h1><table>{rows_html}</table>
<h2>Figures</h2>{img_html}<h2>Failed runs</h2><ul>{fail_html}</ul></body></html>"""
    path = out / "report.html"
    path.write_text(page)
    return path


def _fmt(v) -> str:
    if isinstance(v, float):
        return f"{v:.4g}"
    if isinstance(v, dict):
        return ", ".join(f"{k} {_fmt(x)}" for k, x in v.items())
    return str(v)
