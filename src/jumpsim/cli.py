"""The command line: thin layers over the library.

    jumpsim model [--json] [--osim FILE]
    jumpsim simulate [PATTERN.json] [--duration S] [--json] [--out DIR] [--formats F,...] [--fps N]
                     [--bvh-units m|cm]
    jumpsim pose --squat P [--json] [--png FILE]
    jumpsim optimize --squat P --height H --optimizer cma|bremermann --seed S [--budget N]
                     [--timing maximal|free] [--effort activation|force|volume] [--start PATTERN.json]
                     --out PATTERN.json

User errors (a malformed pattern, a value out of range, an unwritable directory) exit with status 2
and a message that names the field, the value and what is allowed.
"""
from __future__ import annotations

import argparse
import json
import sys
from importlib import resources
from pathlib import Path

from jumpsim.checks import number_in
from jumpsim.export.bvh import DEFAULT_UNITS as DEFAULT_BVH_UNITS, UNITS_PER_M as BVH_UNITS
from jumpsim.export.motion import DEFAULT_FPS
from jumpsim.optimize import DEFAULT_BUDGET, HEIGHT_RANGE, OPTIMIZERS, SQUAT_RANGE, TIMINGS, optimize
from jumpsim.optimize.objectives import DEFAULT_EFFORT, EFFORT_WEIGHTS
from jumpsim.optimize.request import DEFAULT_TIMING
from jumpsim.simulate import DEFAULT_DURATION_S, MAX_DURATION_S

EXIT_USAGE = 2


class UsageError(Exception):
    pass


def _number(flag: str, lo: float, hi: float, unit: str = "", lo_open: bool = False):
    """An argparse type: a number in the library's range, the error naming the flag, value and range."""
    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            value = text
        try:
            return number_in(flag, value, lo, hi, unit, lo_open=lo_open)
        except ValueError as err:
            raise argparse.ArgumentTypeError(str(err)) from None
    return parse


def _read_pattern(path: str | None):
    from jumpsim.pattern import Pattern, PatternError
    if path is None:
        text = resources.files("jumpsim.data").joinpath("example_pattern.json").read_text()
        source = "the built-in example pattern"
    else:
        try:
            text = Path(path).read_text()
        except OSError as err:
            raise UsageError(f"PATTERN {path!r}: cannot read it ({err.strerror})") from err
        source = path
    try:
        return Pattern.from_json(text)
    except PatternError as err:
        raise UsageError(f"{source}: {err}") from err


def cmd_model(args) -> int:
    from jumpsim.model import describe
    info = describe()
    if args.osim:
        from jumpsim.export.osim_model import osim_text
        from jumpsim.files import atomic_write_text
        try:
            atomic_write_text(args.osim, osim_text())
        except OSError as err:
            raise UsageError(f"--osim {args.osim!r}: cannot write it ({err.strerror})") from err
    if args.json:
        print(json.dumps(info, indent=2))
    else:
        print(f"jumpsim model: {len(info['segments'])} segments, {len(info['dofs'])} DOF, "
              f"{len(info['muscles'])} muscles, {info['total_mass_kg']:.2f} kg")
        for m in info["muscles"][len(info["muscles"]) // 2:]:
            print(f"  {m['group']:6s} {m['description']:24s} F_max {m['max_isometric_force_n']:7.1f} N  "
                  f"L_opt {m['optimal_fiber_length_m']:.4f} m  L_slack {m['tendon_slack_length_m']:.4f} m")
        if args.osim:
            print(f"OpenSim model in {args.osim}")
    return 0


def cmd_simulate(args) -> int:
    pattern = _read_pattern(args.pattern)
    from jumpsim.export import ExportError, parse_formats, write_outputs
    from jumpsim.metrics import metrics
    from jumpsim.simulate import simulate
    try:
        formats = parse_formats(args.formats)
    except ExportError as err:
        raise UsageError(str(err)) from err
    traj = simulate(pattern, duration=args.duration)
    summary = metrics(traj).to_dict()
    if args.out:
        try:
            write_outputs(traj, args.out, formats, metrics=summary, fps=args.fps, bvh_units=args.bvh_units)
        except ExportError as err:
            raise UsageError(str(err)) from err
    if args.json:
        print(json.dumps(summary, indent=2))
    else:
        took = (f"took off at {summary['takeoff_time_s']:.3f} s, flight height {summary['flight_height_m']:.3f} m"
                if summary["took_off"] else "did not take off")
        print(f"jump from BCM {summary['start_bcm_height_m']:.3f} m: {took}; peak GRF "
              f"{summary['peak_vertical_grf_bw']:.2f} BW" + (f"; files in {args.out}" if args.out else ""))
    return 0


def cmd_optimize(args) -> int:
    x0 = _read_pattern(args.start) if args.start is not None else None
    try:
        res = optimize(squat_percent=args.squat, height_percent=args.height, optimizer=args.optimizer,
                       seed=args.seed, budget=args.budget, out=args.out, progress=not args.no_progress,
                       nthread=args.threads, max_height_m=args.max_height, timing=args.timing,
                       effort=args.effort, x0=x0, x0_label=Path(args.start).name if args.start is not None else None,
                       restarts=not args.no_restarts)
    except ValueError as err:  # out-of-range inputs, an unwritable --out, a checkpoint of another problem
        raise UsageError(str(err)) from err
    except KeyboardInterrupt:
        print(f"jumpsim: interrupted; run the same command again to resume from {args.out}.checkpoint.pkl",
              file=sys.stderr)
        return 130
    if args.json:
        print(json.dumps(res.metrics, indent=2))
    else:
        m = res.metrics
        took = (f"flight height {m['flight_height_m']:.3f} m, take-off at {m['takeoff_time_s']:.3f} s"
                if m["took_off"] else "no take-off")
        effort = f", effort {res.effort:.4f} s" if res.effort is not None else ""
        print(f"{res.description} {took}{effort}; pattern in {args.out}")
    return 0


def cmd_pose(args) -> int:
    import math
    from jumpsim.model import GROUPS, build
    from jumpsim.pose import EquilibriumError, start_state
    model = build()
    try:
        state = start_state(args.squat, model)
    except EquilibriumError as err:
        print(f"jumpsim: {err}", file=sys.stderr)
        return 1
    info = {"squat_percent": args.squat, "bcm_height_m": float(state.bcm[2]),
            "knee_flexion_deg": state.knee_flexion_deg,
            "joint_angles_deg": {k: round(v, 3) for k, v in state.joint_angles_deg(model).items()},
            "trunk_lean_deg": math.degrees(2 * math.atan2(state.qpos[5], state.qpos[3])),
            "holding_activation": dict(zip(GROUPS, (float(a) for a in state.holding)))}
    if args.png:
        from jumpsim.export.render import pose_image, write_png
        try:
            write_png(Path(args.png), pose_image(model, state))
        except OSError as err:
            raise UsageError(f"--png {args.png!r}: cannot write it ({err.strerror})") from err
    if args.json:
        print(json.dumps(info, indent=2))
    else:
        print(f"squat {args.squat:g}%: BCM {info['bcm_height_m']:.3f} m, knees flexed {state.knee_flexion_deg:.1f} deg, "
              f"trunk lean {info['trunk_lean_deg']:.1f} deg" + (f"; picture in {args.png}" if args.png else ""))
    return 0


def _squat_option(p: argparse.ArgumentParser) -> None:
    p.add_argument("--squat", type=_number("--squat", *SQUAT_RANGE, " %"), default=100.0,
                   help=f"start squat: BCM height in %% of the typical squat's ({SQUAT_RANGE[0]:g}..{SQUAT_RANGE[1]:g}, "
                        "lower is deeper; default 100)")


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="jumpsim", description="Physics-based human vertical jumps.")
    sub = p.add_subparsers(dest="command", required=True)
    m = sub.add_parser("model", help="describe the musculoskeletal model")
    m.add_argument("--json", action="store_true", help="print the description as JSON")
    m.add_argument("--osim", metavar="FILE", help="also write the model for OpenSim 4.6 (.osim) to FILE")
    m.set_defaults(run=cmd_model)
    _simulate_parser(sub.add_parser("simulate", help="simulate a jump from an excitation pattern"))
    q = sub.add_parser("pose", help="a start squat in static equilibrium")
    _squat_option(q)
    q.add_argument("--json", action="store_true", help="print joint angles (deg), BCM height, holding activations")
    q.add_argument("--png", help="render the posture to this PNG file")
    q.set_defaults(run=cmd_pose)
    _optimize_parser(sub.add_parser("optimize", help="optimal excitation pattern: maximal or target-height jump"))
    return p


def _simulate_parser(s: argparse.ArgumentParser) -> None:
    s.add_argument("pattern", nargs="?", help="pattern JSON file (default: the built-in example)")
    s.add_argument("--duration", type=_number("--duration", 0.0, MAX_DURATION_S, " s", lo_open=True),
                   default=DEFAULT_DURATION_S, help=f"simulated time in s (default {DEFAULT_DURATION_S:g})")
    s.add_argument("--json", action="store_true", help="print the jump metrics as JSON")
    s.add_argument("--out", help="write trajectory.npz, summary.json and the other outputs here")
    s.add_argument("--formats", help="comma-separated subset of the outputs to write")
    s.add_argument("--fps", type=float, default=DEFAULT_FPS,
                   help=f"animation frame rate of the BVH and glTF files (default {DEFAULT_FPS:g})")
    s.add_argument("--bvh-units", choices=list(BVH_UNITS), default=DEFAULT_BVH_UNITS,
                   help=f"length unit of the BVH file (default {DEFAULT_BVH_UNITS}): m, Blender's, which reads "
                        "it at true size, or cm, Maya's and MotionBuilder's working unit")
    s.set_defaults(run=cmd_simulate)


def _optimize_parser(o: argparse.ArgumentParser) -> None:
    _squat_option(o)
    o.add_argument("--height", type=_number("--height", *HEIGHT_RANGE, " %"), default=100.0,
                   help=f"jump height in %% of the maximal jump from that start ({HEIGHT_RANGE[0]:g}..{HEIGHT_RANGE[1]:g}, "
                        "default 100 = maximal)")
    o.add_argument("--optimizer", choices=list(OPTIMIZERS), default="cma",
                   help="default cma: " + ", ".join(f"{k} ({v.label})" for k, v in OPTIMIZERS.items()))
    o.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    o.add_argument("--budget", type=int, default=DEFAULT_BUDGET, help=f"simulations (default {DEFAULT_BUDGET})")
    o.add_argument("--out", required=True,
                   help="pattern JSON to write; OUT.checkpoint.pkl lets an interrupted run resume")
    o.add_argument("--json", action="store_true", help="print the jump metrics of the result as JSON")
    o.add_argument("--max-height", type=float, default=None,
                   help="known maximal flight height (m) from that start, for --height < 100")
    o.add_argument("--timing", choices=list(TIMINGS), default=DEFAULT_TIMING,
                   help="for --height < 100: keep the maximal pattern's onsets and offsets and search two "
                        "amplitude gains, monoarticular and biarticular (maximal, default: as people jump lower), "
                        "or search all 39 parameters (free)")
    o.add_argument("--effort", choices=list(EFFORT_WEIGHTS), default=DEFAULT_EFFORT,
                   help="for --height < 100: the mean of the muscles' squared activations, every muscle "
                        "alike (activation, default), or weighted by each muscle's maximal force (force) or "
                        "by its volume, F_max x L_opt (volume)")
    o.add_argument("--start", default=None, metavar="PATTERN.json",
                   help="start the search from this pattern (default for a maximal jump: the shipped "
                        "maximal pattern, or blend of the two around this squat, that scores best from it; "
                        "for a target height: the maximal pattern, with --timing free its magnitudes "
                        "scaled); with --timing maximal, the pattern whose timing is kept")
    o.add_argument("--no-restarts", action="store_true",
                   help="CMA-ES, maximal jump: one run, never restarted from the start when it stalls")
    o.add_argument("--threads", type=int, default=None, help="simulation threads (default: all cores)")
    o.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    o.set_defaults(run=cmd_optimize)


def main(argv: list[str] | None = None) -> int:
    args = parser().parse_args(argv)
    try:
        return args.run(args)
    except UsageError as err:
        print(f"jumpsim: error: {err}", file=sys.stderr)
        return EXIT_USAGE


if __name__ == "__main__":
    sys.exit(main())
