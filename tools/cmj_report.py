"""Measures maximal countermovement jumps against the squat jumps from the same lowest BCM: the
figures of docs/cmj.md.

    python tools/cmj_report.py CMJ.json [CMJ.json ...] [--json OUT.json] [--figure docs/cmj_grf.png]
                               [--filmstrip docs/cmj_filmstrip.png]

Each CMJ.json is a maximal countermovement jump's pattern file (jumpsim optimize --motion cmj
--height 100). The squat jump from the same lowest BCM is the shipped grid's maximal cells' (each
simulated from its squat), their flight height interpolated linearly in the squat percent at the
countermovement jump's lowest BCM; its timing and forces are those of the nearest cell. Prints one
JSON line per jump and a Markdown table.
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from jumpsim.files import atomic_write_json
from jumpsim.metrics import Analysis, metrics
from jumpsim.model import build
from jumpsim.pattern import PatternFile
from jumpsim.pose import typical_squat
from jumpsim.shipped import shipped_max_squats
from jumpsim.optimize.starts import shipped_max_pattern
from jumpsim.simulate import simulate

MAIN_GROUPS = ("GMAXI", "HAMST", "VASTI", "GASTR", "SOLEU", "OPFLE", "RECTF")


def squat_jumps(model) -> dict[float, object]:
    """The shipped grid's maximal squat jumps, by squat percent, simulated from their squats."""
    return {s: simulate(shipped_max_pattern(s), squat_percent=s, model=model) for s in shipped_max_squats()}


def interpolated_flight(sj: dict, percent: float) -> float:
    squats = sorted(sj)
    flights = [metrics(sj[s]).flight_height_m for s in squats]
    return float(np.interp(percent, squats, flights))


def figures(traj, model) -> dict:
    """A jump's timing and forces: the dip start (2 % BW off), the lowest BCM, take-off; unloading,
    peak GRF; the joints' extension onsets and the main groups' force onsets before take-off."""
    m = metrics(traj, model=model)
    jump = Analysis(traj, model)
    lowest_t = float(traj.time[jump.lowest_bcm_index])
    to = m.takeoff_time_s
    before = lambda t: None if t is None else round(1000.0 * (to - t), 1)  # noqa: E731
    return {"flight_height_m": m.flight_height_m, "lowest_bcm_height_m": m.lowest_bcm_height_m,
            "lowest_bcm_percent": m.lowest_bcm_percent, "takeoff_time_s": to,
            "movement_s": m.pushoff_duration_s, "propulsion_s": to - lowest_t, "unloading_grf_bw": m.unloading_grf_bw,
            "peak_vertical_grf_bw": m.peak_vertical_grf_bw, "bcm_height_at_peak_grf_m": m.bcm_height_at_peak_grf_m,
            "flight_rotation_deg": m.flight_rotation_deg, "heel_lift_mm": 1000.0 * jump.heel_lift_m,
            "extension_onset_before_takeoff_ms": {j: before(t) for j, t in m.extension_onset_s.items()},
            "force_onset_before_takeoff_ms": {g: before(m.force_onset_s[g]) for g in MAIN_GROUPS},
            "force_onset_order": [g for g in m.force_onset_order if g in MAIN_GROUPS]}


def measure(paths: list[str]) -> list[dict]:
    model = build()
    sj = squat_jumps(model)
    rows = []
    for path in paths:
        file = PatternFile.read(path)
        if file.motion != "cmj":
            raise SystemExit(f"{path}: a {file.motion} pattern file, not a countermovement jump's")
        cmj = figures(simulate(file.pattern, model=model), model)
        nearest = min(sj, key=lambda s: abs(s - cmj["lowest_bcm_percent"]))
        rows.append({"file": Path(path).name, "depth_percent": file.depth_percent,
                     "evaluations": file.provenance.get("evaluations"), "cmj": cmj,
                     "sj_flight_height_m": interpolated_flight(sj, cmj["lowest_bcm_percent"]),
                     "sj_nearest_squat_percent": nearest, "sj_nearest": figures(sj[nearest], model)})
        rows[-1]["cmj_minus_sj_cm"] = 100.0 * (cmj["flight_height_m"] - rows[-1]["sj_flight_height_m"])
    return rows


def table(rows: list[dict]) -> str:
    head = ("| depth asked | lowest BCM | CMJ flight | SJ flight, same lowest BCM | CMJ - SJ | dip start to take-off "
            "| lowest BCM to take-off | unloading | peak GRF (SJ) | hip, knee, ankle extend before take-off |\n"
            "|---|---|---|---|---|---|---|---|---|---|")
    lines = [head]
    for r in rows:
        c, s = r["cmj"], r["sj_nearest"]
        ext = ", ".join(f"{c['extension_onset_before_takeoff_ms'][j]:.0f}" for j in ("hip", "knee", "ankle"))
        lines.append(f"| {r['depth_percent']:g} % | {c['lowest_bcm_height_m']:.3f} m ({c['lowest_bcm_percent']:.1f} %) "
                     f"| {c['flight_height_m']:.3f} m | {r['sj_flight_height_m']:.3f} m | {r['cmj_minus_sj_cm']:+.1f} cm "
                     f"| {c['movement_s']:.2f} s | {c['propulsion_s']:.2f} s (SJ {s['movement_s']:.2f} s) "
                     f"| {c['unloading_grf_bw']:.2f} BW | {c['peak_vertical_grf_bw']:.2f} ({s['peak_vertical_grf_bw']:.2f}) BW "
                     f"| {ext} ms |")
    return "\n".join(lines)


def grf_figure(path: Path, cmj_path: str) -> None:
    """The vertical GRF of a countermovement jump and of the squat jump from its lowest BCM's nearest
    squat, against time to take-off and against BCM height (as Bobbert & Casius 2005, Fig. 1)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from jumpsim.files import atomic_write
    model = build()
    cmj = simulate(PatternFile.read(cmj_path).pattern, model=model)
    percent = metrics(cmj, model=model).lowest_bcm_percent
    squat = min(shipped_max_squats(), key=lambda s: abs(s - percent))
    sj = simulate(shipped_max_pattern(squat), squat_percent=squat, model=model)
    fig, (a, b) = plt.subplots(1, 2, figsize=(10, 4))
    for traj, label in ((cmj, "countermovement jump"), (sj, f"squat jump from {squat:g} %")):
        jump = Analysis(traj, model)
        k = jump.ground_end
        fz = jump.vertical_grf[:k] / traj.body_weight_n
        a.plot(traj.time[:k] - jump.takeoff.time_s, fz, label=label)
        b.plot(traj.bcm_pos[:k, 2], fz, label=label)
    a.set(xlabel="time to take-off (s)", ylabel="vertical GRF (body weights)")
    b.set(xlabel="BCM height (m)", ylabel="vertical GRF (body weights)")
    for ax in (a, b):
        ax.axhline(1.0, color="grey", lw=0.5)
        ax.legend()
    fig.tight_layout()
    atomic_write(path, lambda tmp: fig.savefig(tmp, dpi=110))
    plt.close(fig)


def filmstrip(path: Path, cmj_path: str) -> None:
    """A countermovement jump every 50 ms, from standing to the flight."""
    from jumpsim.export import render
    model = build()
    traj = simulate(PatternFile.read(cmj_path).pattern, model=model)
    times = render.filmstrip_times(float(traj.time[-1] - traj.time[0]), 0.05)
    frames = render.render_frames(traj, model, times, 400, 304)
    render.write_png(path, render.filmstrip_image(frames, times, per_row=13))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("files", nargs="+")
    ap.add_argument("--json", type=Path)
    ap.add_argument("--figure", type=Path, help="the GRF figure of the first file's jump")
    ap.add_argument("--filmstrip", type=Path, help="the filmstrip of the first file's jump")
    args = ap.parse_args()
    rows = measure(args.files)
    for r in rows:
        print(json.dumps(r))
    print(table(rows))
    if args.json:
        atomic_write_json(args.json, {"typical_squat_bcm_m": float(typical_squat().bcm[2]), "jumps": rows})
    if args.figure:
        grf_figure(args.figure, args.files[0])
    if args.filmstrip:
        filmstrip(args.filmstrip, args.files[0])
    sys.stdout.flush()


if __name__ == "__main__":
    main()
