"""A self-contained report.html: the video, the filmstrip, the plots and the metrics in one page
(every picture and the video embedded as base64 data URIs, so the file can be mailed on its own)."""
from __future__ import annotations

import base64
import html
import json
from pathlib import Path

MIME = {".mp4": "video/mp4", ".gif": "image/gif", ".png": "image/png", ".svg": "image/svg+xml"}


def _uri(path: Path) -> str:
    return f"data:{MIME[path.suffix]};base64,{base64.b64encode(path.read_bytes()).decode('ascii')}"


def _cell(v) -> str:
    """A metric as table text: floats to 4 digits, lists and per-group/per-joint dicts spelled out."""
    if isinstance(v, float):
        return f"{v:.4g}"
    if isinstance(v, list):
        return ", ".join(map(_cell, v))
    if isinstance(v, dict):
        return ", ".join(f"{k}: {_cell(x)}" for k, x in v.items())
    return str(v)


def report_html(paths: dict, metrics: dict | None) -> str:
    parts = ["<!DOCTYPE html>", '<html lang="en"><head><meta charset="utf-8">',
             "<title>jumpsim: simulated squat jump</title>",
             "<style>body{font-family:sans-serif;max-width:1200px;margin:2em auto;padding:0 1em}"
             "img,video{max-width:100%}table{border-collapse:collapse}"
             "td,th{border:1px solid #ccc;padding:3px 8px;text-align:left}</style></head><body>",
             "<h1>Simulated squat jump</h1>"]
    if metrics:
        parts.append("<h2>Metrics</h2><table>")
        for k, v in metrics.items():
            parts.append(f"<tr><th>{html.escape(k)}</th><td>{html.escape(_cell(v))}</td></tr>")
        parts.append("</table>")
    if "mp4" in paths:
        parts.append("<h2>Video (real time)</h2>"
                     f'<video controls loop autoplay muted playsinline src="{_uri(paths["mp4"])}"></video>')
    elif "gif" in paths:
        parts.append(f'<h2>Animation (real time)</h2><img alt="jump animation" src="{_uri(paths["gif"])}">')
    if "png" in paths:
        parts.append(f'<h2>Filmstrip</h2><img alt="filmstrip" src="{_uri(paths["png"])}">')
    for name, files in paths.get("plots", {}).items():
        png = [p for p in files if p.suffix == ".png"]
        if png:
            parts.append(f'<h2>{html.escape(name.replace("_", " "))}</h2>'
                         f'<img alt="{html.escape(name)}" src="{_uri(png[0])}">')
    parts.append("<p>Written by jumpsim. Muscles in the video: blue relaxed, red fully active; "
                 "yellow: the body centre of mass and its path.</p></body></html>")
    return "\n".join(parts) + "\n"


def metrics_json(metrics: dict) -> str:
    return json.dumps(metrics, indent=2) + "\n"
