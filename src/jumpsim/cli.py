"""The command line: thin layers over the library.

    jumpsim model --json
    jumpsim simulate [PATTERN.json] [--duration S] [--json] [--out DIR]

User errors (a malformed pattern, a value out of range, an unwritable directory) exit with status 2
and a message that names the field, the value and what is allowed.
"""
from __future__ import annotations

import argparse
import json
import sys
from importlib import resources
from pathlib import Path

EXIT_USAGE = 2


class UsageError(Exception):
    pass


def _positive_seconds(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"--duration {text!r}: must be a number of seconds") from None
    from jumpsim.simulate import MAX_DURATION_S
    if not 0 < value <= MAX_DURATION_S:
        raise argparse.ArgumentTypeError(f"--duration {text}: out of range, allowed (0, {MAX_DURATION_S}] s")
    return value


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
    if args.json:
        print(json.dumps(info, indent=2))
    else:
        print(f"jumpsim model: {len(info['segments'])} segments, {len(info['dofs'])} DOF, "
              f"{len(info['muscles'])} muscles, {info['total_mass_kg']:.2f} kg")
        for m in info["muscles"][len(info["muscles"]) // 2:]:
            print(f"  {m['group']:6s} {m['description']:24s} F_max {m['max_isometric_force_n']:7.1f} N  "
                  f"L_opt {m['optimal_fiber_length_m']:.4f} m  L_slack {m['tendon_slack_length_m']:.4f} m")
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
            write_outputs(traj, args.out, formats, metrics=summary, fps=args.fps)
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


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="jumpsim", description="Physics-based human vertical jumps.")
    sub = p.add_subparsers(dest="command", required=True)
    m = sub.add_parser("model", help="describe the musculoskeletal model")
    m.add_argument("--json", action="store_true", help="print the description as JSON")
    m.set_defaults(run=cmd_model)
    s = sub.add_parser("simulate", help="simulate a jump from an excitation pattern")
    s.add_argument("pattern", nargs="?", help="pattern JSON file (default: the built-in example)")
    s.add_argument("--duration", type=_positive_seconds, default=0.6, help="simulated time in s (default 0.6)")
    s.add_argument("--json", action="store_true", help="print the jump metrics as JSON")
    s.add_argument("--out", help="write trajectory.npz, summary.json and the other outputs here")
    s.add_argument("--formats", help="comma-separated subset of the outputs to write")
    s.add_argument("--fps", type=float, default=120.0, help="animation frame rate of the BVH and glTF files (default 120)")
    s.set_defaults(run=cmd_simulate)
    return p


def main(argv: list[str] | None = None) -> int:
    args = parser().parse_args(argv)
    try:
        return args.run(args)
    except UsageError as err:
        print(f"jumpsim: error: {err}", file=sys.stderr)
        return EXIT_USAGE


if __name__ == "__main__":
    sys.exit(main())
