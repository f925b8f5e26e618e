"""report.html: the run's summary and figures in one self-contained page (figures embedded as PNG data)."""

from __future__ import annotations

import base64
import html
import json
import math
from pathlib import Path

__all__ = ["mission_html"]

_CAPTIONS = {
    "map": "Mission map: both tracks, the coverage path, sonar detections, LiDAR obstacles, true and estimated target.",
    "fig07_sonar": "Sonar target detection, the confirming sweep (cf. paper Fig 7).",
    "fig08_lidar": "LiDAR detection, one frame (cf. paper Fig 8).",
    "fig15_auv_track": "AUV path following (cf. paper Fig 15).",
    "fig16_auv_heading_depth": "AUV heading and depth (cf. paper Fig 16).",
    "fig17_usv_track": "USV path following to the /target stand-off (cf. paper Fig 17).",
    "fig18_usv_heading": "USV heading vs LOS command; DP after arrival (cf. paper Fig 18).",
    "fig19_usv_cte": "LOS cross-track error e(t) (cf. paper Fig 19).",
}


def _fmt(v) -> str:
    if isinstance(v, float):
        return "&mdash;" if not math.isfinite(v) else f"{v:.3f}"
    if v is None:
        return "&mdash;"
    if isinstance(v, (list, tuple)):
        if v and all(isinstance(x, (int, float)) for x in v):
            return "(" + ", ".join(f"{x:.2f}" for x in v) + ")"
        return html.escape(json.dumps(v)[:300])
    return html.escape(str(v))


def mission_html(summary: dict, figures: dict[str, str], fig_dir: str | Path, path: str | Path) -> None:
    """Write report.html (figures read from fig_dir and embedded)."""
    fig_dir = Path(fig_dir)
    rows = "\n".join(f"<tr><th>{html.escape(k)}</th><td>{_fmt(v)}</td></tr>" for k, v in summary.items()
                     if not k.startswith("transitions"))
    trans = "".join(f"<li>{html.escape(who)}: " + ", ".join(f"{t:.1f} s {a}&rarr;{b}" for t, a, b in summary.get(k, []))
                    + "</li>" for who, k in (("AUV", "transitions_auv"), ("USV", "transitions_usv")))
    figs = []
    for name, f in figures.items():
        data = base64.b64encode((fig_dir / f).read_bytes()).decode()
        figs.append(f'<figure><img src="data:image/png;base64,{data}" alt="{html.escape(name)}">'
                    f"<figcaption>{html.escape(_CAPTIONS.get(name, name))}</figcaption></figure>")
    ok = summary.get("outcome") == summary.get("expected_outcome")
    page = f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>seatandem mission: {html.escape(str(summary.get('scenario')))}</title>
<style>body{{font-family:sans-serif;max-width:1100px;margin:auto;padding:1em}} table{{border-collapse:collapse}}
th,td{{border:1px solid #ccc;padding:2px 8px;text-align:left;font-size:90%}} figure{{margin:1em 0}}
img{{max-width:100%}} .ok{{color:#070}} .bad{{color:#a00}}</style></head><body>
<h1>Mission {html.escape(str(summary.get('scenario')))} (seed {summary.get('seed')})</h1>
<p class="{'ok' if ok else 'bad'}">Outcome: <b>{html.escape(str(summary.get('outcome')))}</b>
(expected {html.escape(str(summary.get('expected_outcome')))})</p>
<p>Co-operative AUV + USV mission after Villa et al. 2020 (Sections 3.2.3, 4.2-4.3, Figs 9, 12-19).</p>
<h2>Summary</h2><table>{rows}</table>
<h2>State transitions (Fig 9)</h2><ul>{trans}</ul>
<h2>Figures</h2>{''.join(figs)}
</body></html>
"""
    Path(path).write_text(page, encoding="utf-8")
