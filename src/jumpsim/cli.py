"""The command line: thin layers over the library.

    jumpsim jump [--squat P] [--height H] [--landing] [--json] [--out DIR] ...   (the main job)
    jumpsim jump --motion cmj [--depth D] [--height H] ...  (experimental: a countermovement jump)
    jumpsim model [--json] [--osim FILE]
    jumpsim simulate [PATTERN.json] [--squat P] [--duration S] [--json] [--out DIR] [--formats F,...]
                     [--fps N] [--bvh-units m|cm]
    jumpsim pose --squat P [--json] [--png FILE]
    jumpsim optimize --squat P --height H --optimizer cma|bremermann --seed S [--budget N]
                     [--timing maximal|free] [--effort activation|force|volume] [--start PATTERN.json]
                     --out PATTERN.json
    jumpsim optimize --motion cmj --depth D --height H ...   (experimental: a countermovement jump)
    jumpsim train-grid --store DIR [--motion cmj --depths 80:120:5] ...; jumpsim train-network --store DIR --out W

User errors (a malformed pattern, a value out of range, an unwritable directory) exit with status 2
and a message that names the field, the value and what is allowed.
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from jumpsim.checks import integer_in, number_in
from jumpsim.export.bvh import DEFAULT_UNITS as DEFAULT_BVH_UNITS, UNITS_PER_M as BVH_UNITS
from jumpsim.export.motion import DEFAULT_FPS
from jumpsim.optimize import DEFAULT_BUDGET, OPTIMIZERS, TIMINGS, optimize
from jumpsim.ranges import DEFAULT_MOTION, DEPTH_RANGE, HEIGHT_RANGE, MOTION_NAMES, MOTIONS, SQUAT_RANGE
from jumpsim.optimize.objectives import DEFAULT_EFFORT, EFFORT_WEIGHTS
from jumpsim.optimize.request import DEFAULT_TIMING
from jumpsim.simulate import CMJ_DURATION_S, DEFAULT_DURATION_S, MAX_DURATION_S
from jumpsim.train.spec import MAXIMAL_STARTS, GridSpec
from jumpsim.train.training import HIDDEN_SIZES

EXIT_USAGE = 2
LANDING_HELP = ("experimental: simulate the whole jump, through the landing to standing, with the landing "
                "controller, to 0.3 s after it comes to rest (--duration is then its own)")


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


def _read_pattern_file(path: str | None):
    """The pattern file at path (default: the shipped example, the maximal jump from the typical squat)."""
    from jumpsim.pattern import PatternError, PatternFile
    if path is None:
        from jumpsim.shipped import example_pattern_file
        return example_pattern_file()
    try:
        return PatternFile.read(path)
    except OSError as err:
        raise UsageError(f"PATTERN {path!r}: cannot read it ({err.strerror})") from err
    except PatternError as err:
        raise UsageError(f"{path}: {err}") from err


def _read_pattern(path: str | None):
    return _read_pattern_file(path).pattern


def _writing(flag: str, path: str, write) -> None:
    """Runs write(); a file that cannot be written is a usage error naming the option and the path."""
    try:
        write()
    except OSError as err:
        raise UsageError(f"{flag} {path!r}: cannot write it ({err.strerror})") from err


def cmd_model(args) -> int:
    from jumpsim.model import describe
    info = describe()
    if args.osim:
        from jumpsim.export.osim_model import osim_text
        from jumpsim.files import atomic_write_text
        _writing("--osim", args.osim, lambda: atomic_write_text(args.osim, osim_text()))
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


def _formats(args) -> set[str]:
    from jumpsim.export import ExportError, parse_formats
    try:
        return parse_formats(args.formats)
    except ExportError as err:
        raise UsageError(str(err)) from err


def _report(traj, summary: dict, formats: set[str], args, pattern_file=None) -> None:
    """Writes the outputs (with --out; the pattern file too, as pattern.json) and prints the summary
    (--json) or one line."""
    from jumpsim.export import ExportError, write_outputs
    if args.out:
        try:
            write_outputs(traj, args.out, formats, metrics=summary, fps=args.fps, bvh_units=args.bvh_units,
                          pattern=pattern_file.to_dict() if pattern_file is not None else None)
        except ExportError as err:
            raise UsageError(str(err)) from err
    if args.json:
        print(json.dumps(summary, indent=2))
    else:
        took = (f"took off at {summary['takeoff_time_s']:.3f} s, flight height {summary['flight_height_m']:.3f} m"
                if summary["took_off"] else "did not take off")
        source = {"file": " (the file's)", "default": " (the file records none)"}.get(summary.get("squat_source"), "")
        landed = ""
        if summary.get("landing"):
            rest = (f"at rest {summary['rest_time_s']:.2f} s after touchdown" if summary["at_rest"]
                    else "not at rest")
            landed = (f"; landed at {summary['touchdown_time_s']:.3f} s, " + ("fell, " if summary["fell"] else "")
                      + rest if summary["touchdown_time_s"] is not None else "; never landed")
        start = (f"countermovement jump from standing, BCM {summary['start_bcm_height_m']:.3f} m, down to "
                 f"{summary['lowest_bcm_height_m']:.3f} m ({summary['lowest_bcm_percent']:.1f} % on the squat's scale)"
                 if summary.get("motion") == "cmj" else
                 f"jump from the {summary['squat_percent']:g} % squat{source}, BCM {summary['start_bcm_height_m']:.3f} m")
        print(f"{start}: {took}; peak GRF {summary['peak_vertical_grf_bw']:.2f} BW{landed}"
              + (f"; files in {args.out}" if args.out else ""))


def cmd_simulate(args) -> int:
    from dataclasses import replace
    from jumpsim.metrics import metrics
    from jumpsim.simulate import simulate
    file, source = _simulated_start(_read_pattern_file(args.pattern), args)
    formats = _formats(args)
    landing = file.landing if args.landing is None else args.landing
    file = replace(file, landing=landing)
    traj = simulate(file.pattern, duration=args.duration, squat_percent=file.squat_percent, landing=landing)
    recorded = {k: v for k, v in (("depth_percent", file.depth_percent), ("height_percent", file.height_percent))
                if v is not None}
    summary = {**metrics(traj).to_dict(), **_landing_figures(traj, landing), "landing": landing,
               "squat_percent": file.squat_percent, "squat_source": source, **recorded}
    _report(traj, summary, formats, args, file)
    return 0


def _simulated_start(file, args):
    """The file as simulated and where its start comes from: a squat jump from --squat ("option"),
    the squat the file records ("file") or the typical one ("default"); a countermovement jump
    (experimental) from standing, where --squat is refused."""
    if file.motion == "cmj":
        if args.squat is not None:
            raise UsageError(f"--squat {args.squat:g}: {args.pattern} is a countermovement jump (motion cmj), which "
                             "starts standing")
        return file, "standing"
    source = "option" if args.squat is not None else "file" if file.squat_percent is not None else "default"
    return file.started_from(args.squat if args.squat is not None else file.start_squat_percent), source


def _landing_figures(traj, landing: bool) -> dict:
    if not landing:
        return {}
    from jumpsim.landing import landing_metrics
    return landing_metrics(traj)


def cmd_jump(args) -> int:
    from jumpsim.generate import generate, load_network
    from jumpsim.train.network import NetworkError
    formats = _formats(args)
    start = _motion_start(args)
    try:
        network = load_network(args.network, motion=args.motion)
        if network.motion != args.motion:
            raise UsageError(f"--network {args.network}: a {network.motion} network, for --motion {args.motion}")
    except NetworkError as err:
        raise UsageError(str(err)) from err
    jump = generate(height_percent=args.height, network=network, refine=not args.no_refine, landing=args.landing,
                    **start)
    summary = jump.summary()
    _report(jump.trajectory, summary, formats, args, jump.pattern_file())
    if not summary["on_target"] and not args.no_refine:
        print(f"jumpsim: warning: the jump flies {summary['flight_height_m']:.4f} m, "
              f"{1000 * (summary['flight_height_m'] - summary['target_flight_height_m']):+.1f} mm from its target "
              f"{summary['target_flight_height_m']:.4f} m" + (" (the countermovement jump's network is experimental: "
                                                              "docs/cmj.md)" if args.motion == "cmj" else ""),
              file=sys.stderr)
    return 0


def cmd_train_grid(args) -> int:
    from jumpsim.train import GridSpec, GridStoreError, build_grid, make_executor
    try:
        options = {"maximal_budget": args.budget, "origin_budget": args.origin_budget,
                   "lower_budget": args.lower_budget, "checkpoint_every": args.checkpoint_every,
                   "rotation_margin_deg": args.rotation_margin, "maximal_start": args.maximal_start}
        if args.origin_seeds is not None:
            options["origin_seeds"] = tuple(integer_in("--origin-seeds", int(s), 0, 2 ** 32 - 1)
                                            for s in args.origin_seeds.split(",") if s.strip())
        if args.origin_start is not None:
            options["origin_start"] = tuple(_read_pattern(args.origin_start).vector())
        spec = GridSpec.parse(_grid_starts(args), args.heights, motion=args.motion,
                              **{k: v for k, v in options.items() if v is not None})
        executor = make_executor(args.workers, args.dask_local, args.scheduler)
    except (ValueError, RuntimeError) as err:
        raise UsageError(str(err)) from err
    try:
        print(f"grid of {len(spec.cells())} cells in {args.store} on {executor.describe()}", file=sys.stderr)
        cells = build_grid(args.store, spec, executor, progress=not args.no_progress)
    except GridStoreError as err:
        raise UsageError(str(err)) from err
    except KeyboardInterrupt:
        print(f"jumpsim: interrupted; run the same command again to finish {args.store}", file=sys.stderr)
        return 130
    finally:
        executor.close()
    print(f"{len(cells)} cells in {args.store}")
    return 0


def _grid_starts(args) -> str | None:
    """The grid's first axis: a squat jump grid's --squats, a countermovement jump grid's --depths."""
    given, other = ("depths", "squats") if args.motion == "cmj" else ("squats", "depths")
    if getattr(args, other) is not None:
        raise UsageError(f"--{other} {getattr(args, other)}: not for --motion {args.motion}, whose grid takes --{given}")
    return getattr(args, given)


def cmd_train_network(args) -> int:
    from jumpsim.train import GridStoreError
    from jumpsim.train.training import train_network
    try:
        sizes = [integer_in("--hidden", int(h), 1, 64) for h in args.hidden.split(",")]
        checkpoint = Path(f"{args.out}.cv.json")  # a killed run's rerun resumes the search
        net, table = train_network(args.store, sizes, folds=args.folds, seed=args.seed, checkpoint=checkpoint)
        net.save(args.out)
        checkpoint.unlink(missing_ok=True)
    except (ValueError, GridStoreError, OSError) as err:
        raise UsageError(str(err)) from err
    for hidden, errors in table.items():
        mark = "  <- chosen" if hidden == net.hidden else ""
        print(f"hidden {hidden:3d}: RMSE training {errors['rmse_train']:.4f}, held out {errors['rmse_heldout']:.4f}"
              f"{mark}")
    print(f"network with {net.hidden} hidden units: training RMSE {net.meta['training']['rmse_train']:.4f} "
          f"(fractions of each parameter's range); weights in {args.out}")
    return 0


def cmd_serve(args) -> int:
    import ipaddress
    import threading
    import webbrowser
    try:
        import uvicorn
        from jumpsim.web import create_app
    except ImportError as err:
        raise UsageError(f"jumpsim serve needs the web extra: pip install 'jumpsim[web]' ({err.name} is missing)") from err
    from jumpsim.train.network import NetworkError
    try:
        port = integer_in("--port", args.port, 0, 65535)
        app = create_app(network=args.network, processes=integer_in("--workers", args.workers, 1, 64),
                         cache_size=integer_in("--cache-size", args.cache_size, 1))
    except (NetworkError, ValueError) as err:
        raise UsageError(str(err)) from err
    try:
        loopback = args.host == "localhost" or ipaddress.ip_address(args.host).is_loopback
    except ValueError:
        loopback = False
    if not loopback:
        print(f"jumpsim: serving on {args.host}: anyone who can reach this machine on port {port} can use the page "
              "and the API (generate jumps, download them); there is no login and no TLS", file=sys.stderr)
    url = f"http://{'[' + args.host + ']' if ':' in args.host else args.host}:{port}/"
    if args.open:
        threading.Timer(2.0, webbrowser.open, (url,)).start()
    print(f"jumpsim: the page at {url}, the API at {url}docs", file=sys.stderr)
    uvicorn.run(app, host=args.host, port=port, log_level="warning")
    return 0


def _motion_start(args) -> dict:
    """The motion and its start of a command's options: a squat jump's --squat (default 100), a
    countermovement jump's --depth (default 100); the other one is a usage error."""
    if args.motion == "cmj" and args.squat is not None:
        raise UsageError(f"--squat {args.squat:g}: not for --motion cmj, which starts standing; its dip's depth is "
                         f"--depth ({DEPTH_RANGE[0]:g}..{DEPTH_RANGE[1]:g} %)")
    if args.motion == "sj" and args.depth is not None:
        raise UsageError(f"--depth {args.depth:g}: only for --motion cmj (a squat jump starts from --squat)")
    if args.motion == "cmj":
        return {"motion": "cmj", "depth_percent": args.depth}
    return {"squat_percent": 100.0 if args.squat is None else args.squat}


def cmd_optimize(args) -> int:
    x0 = _read_pattern(args.start) if args.start is not None else None
    start = _motion_start(args)
    if x0 is not None and x0.motion != args.motion:
        raise UsageError(f"--start {args.start}: a {x0.motion} pattern, for --motion {args.motion}")
    try:
        res = optimize(height_percent=args.height, **start, optimizer=args.optimizer,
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
        _writing("--png", args.png, lambda: write_png(Path(args.png), pose_image(model, state)))
    if args.json:
        print(json.dumps(info, indent=2))
    else:
        print(f"squat {args.squat:g}%: BCM {info['bcm_height_m']:.3f} m, knees flexed {state.knee_flexion_deg:.1f} deg, "
              f"trunk lean {info['trunk_lean_deg']:.1f} deg" + (f"; picture in {args.png}" if args.png else ""))
    return 0


def _squat_option(p: argparse.ArgumentParser, default: float | None = 100.0,
                  default_text: str = "100") -> None:
    p.add_argument("--squat", type=_number("--squat", *SQUAT_RANGE, " %"), default=default,
                   help=f"start squat: BCM height in %% of the typical squat's ({SQUAT_RANGE[0]:g}..{SQUAT_RANGE[1]:g}, "
                        f"lower is deeper; default {default_text})")


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="jumpsim", description="Physics-based human vertical jumps.")
    sub = p.add_subparsers(dest="command", required=True)
    m = sub.add_parser("model", help="describe the musculoskeletal model")
    m.add_argument("--json", action="store_true", help="print the description as JSON")
    m.add_argument("--osim", metavar="FILE", help="also write the model for OpenSim 4.6 (.osim) to FILE")
    m.set_defaults(run=cmd_model)
    _jump_parser(sub.add_parser("jump", help="generate a jump from a start squat and a height (the main job)"))
    _simulate_parser(sub.add_parser("simulate", help="simulate a jump from an excitation pattern"))
    q = sub.add_parser("pose", help="a start squat in static equilibrium")
    _squat_option(q)
    q.add_argument("--json", action="store_true", help="print joint angles (deg), BCM height, holding activations")
    q.add_argument("--png", help="render the posture to this PNG file")
    q.set_defaults(run=cmd_pose)
    _optimize_parser(sub.add_parser("optimize", help="optimal excitation pattern: maximal or target-height jump"))
    _train_grid_parser(sub.add_parser("train-grid", help="build or resume the training grid of optimal patterns"))
    _train_network_parser(sub.add_parser("train-network", help="fit the network to a finished grid"))
    _serve_parser(sub.add_parser("serve", help="the web page: two sliders, a 3D jump, its files (and the API)"))
    return p


def _output_options(s: argparse.ArgumentParser) -> None:
    s.add_argument("--json", action="store_true", help="print the jump's figures as JSON")
    s.add_argument("--out", help="write trajectory.npz, summary.json and the other outputs here")
    s.add_argument("--formats", help="comma-separated subset of the outputs to write")
    s.add_argument("--fps", type=float, default=DEFAULT_FPS,
                   help=f"animation frame rate of the BVH and glTF files (default {DEFAULT_FPS:g})")
    s.add_argument("--bvh-units", choices=list(BVH_UNITS), default=DEFAULT_BVH_UNITS,
                   help=f"length unit of the BVH file (default {DEFAULT_BVH_UNITS}): m, Blender's, which reads "
                        "it at true size, or cm, Maya's and MotionBuilder's working unit")


def _motion_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("--motion", choices=list(MOTIONS), default=DEFAULT_MOTION,
                   help="the motion: " + ", ".join(f"{k} ({v})" for k, v in MOTION_NAMES.items())
                        + f"; default {DEFAULT_MOTION}; cmj is experimental")
    p.add_argument("--depth", type=_number("--depth", *DEPTH_RANGE, " %"), default=None,
                   help=f"--motion cmj: the dip's depth, its lowest BCM height in %% of the typical squat's "
                        f"({DEPTH_RANGE[0]:g}..{DEPTH_RANGE[1]:g}, lower is deeper; default 100)")


def _height_option(p: argparse.ArgumentParser, default: float) -> None:
    p.add_argument("--height", type=_number("--height", *HEIGHT_RANGE, " %"), default=default,
                   help=f"jump height in %% of the maximal jump from that start ({HEIGHT_RANGE[0]:g}..{HEIGHT_RANGE[1]:g}, "
                        f"default {default:g}; 100 = maximal)")


def _jump_parser(j: argparse.ArgumentParser) -> None:
    _squat_option(j, None, "100")
    _motion_options(j)
    _height_option(j, 100.0)
    _output_options(j)
    j.add_argument("--no-refine", action="store_true",
                   help="the network's pattern as it is, not refined to the exact height")
    j.add_argument("--network", metavar="WEIGHTS.json",
                   help="network weights (default: the shipped network of the motion)")
    j.add_argument("--landing", action="store_true", help=LANDING_HELP)
    j.set_defaults(run=cmd_jump)


def _train_grid_parser(g: argparse.ArgumentParser) -> None:
    spec = GridSpec()  # the defaults, stated in the help as the library has them

    def default(values) -> str:
        return ",".join(f"{v:g}" for v in values)

    g.add_argument("--store", required=True, help="the grid's folder: one file per cell; a rerun resumes it")
    g.add_argument("--motion", choices=list(MOTIONS), default=DEFAULT_MOTION,
                   help="the grid's motion: " + ", ".join(f"{k} ({v})" for k, v in MOTION_NAMES.items()) +
                        f" (default {DEFAULT_MOTION}; cmj is experimental)")
    g.add_argument("--squats", default=None, help=f"FIRST:LAST:STEP or a list (default {default(spec.squats)})")
    g.add_argument("--depths", default=None,
                   help=f"--motion cmj: its depths, FIRST:LAST:STEP or a list "
                        f"(default {default(GridSpec(motion='cmj').squats)})")
    g.add_argument("--heights", default=None,
                   help=f"FIRST:LAST:STEP or a list, with 100 (default {default(spec.heights)})")
    g.add_argument("--budget", type=int, default=None,
                   help=f"simulations per maximal cell (default {spec.maximal_budget})")
    g.add_argument("--origin-budget", type=int, default=None,
                   help=f"simulations per origin run (default {spec.origin_budget})")
    g.add_argument("--lower-budget", type=int, default=None,
                   help=f"simulations per lower cell (default {spec.lower_budget})")
    g.add_argument("--origin-seeds", default=None, metavar="S,S,...",
                   help=f"seeds of the origin runs from the naive squat jump (default {default(spec.origin_seeds)}; "
                        "may be empty with --origin-start)")
    g.add_argument("--origin-start", metavar="PATTERN.json", default=None,
                   help="a maximal pattern the origin cell also refines (e.g. the previous model's)")
    g.add_argument("--checkpoint-every", type=int, default=None, metavar="N",
                   help=f"simulations between a cell's checkpoints (default {spec.checkpoint_every})")
    g.add_argument("--maximal-start", choices=list(MAXIMAL_STARTS), default=None,
                   help="a maximal cell's start: its inner neighbour's pattern (default), or the naive jump, "
                        "each cell a search of its own")
    g.add_argument("--rotation-margin", type=float, default=None, metavar="DEG",
                   help=f"the maximal cells' flight rotation this far inside its form limit "
                        f"(default {spec.rotation_margin_deg:g})")
    where = g.add_mutually_exclusive_group()
    where.add_argument("--workers", type=int, default=None, help="local worker processes (default: one per core)")
    where.add_argument("--dask-local", type=int, default=None, metavar="N",
                       help="a Dask LocalCluster of N worker processes (pip install 'jumpsim[dask]')")
    where.add_argument("--scheduler", default=None, metavar="ADDRESS",
                       help="the address of a running Dask scheduler, e.g. tcp://host:8786")
    g.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    g.set_defaults(run=cmd_train_grid)


def _train_network_parser(t: argparse.ArgumentParser) -> None:
    t.add_argument("--store", required=True, help="a finished grid (jumpsim train-grid)")
    t.add_argument("--out", required=True, metavar="WEIGHTS.json", help="the weights file to write")
    t.add_argument("--hidden", default=",".join(map(str, HIDDEN_SIZES)),
                   help="hidden sizes to choose from by held-out error (default %(default)s)")
    t.add_argument("--folds", type=int, default=5, help="cross-validation folds over the cells (default 5)")
    t.add_argument("--seed", type=int, default=0, help="random seed of the folds and starts (default 0)")
    t.set_defaults(run=cmd_train_network)


def _serve_parser(s: argparse.ArgumentParser) -> None:
    s.add_argument("--host", default="127.0.0.1",
                   help="address to listen on (default 127.0.0.1: this machine only; another address, such as "
                        "0.0.0.0, lets anyone who reaches it use the page and the API: no login, no TLS)")
    s.add_argument("--port", type=int, default=8000, help="port (default 8000)")
    s.add_argument("--open", action="store_true", help="open the page in a web browser")
    s.add_argument("--network", metavar="WEIGHTS.json", help="network weights (default: the shipped network)")
    s.add_argument("--workers", type=int, default=2, help="processes making jumps (default 2)")
    s.add_argument("--cache-size", type=int, default=64, help="jumps kept, about 1 MB each on disk (default 64)")
    s.set_defaults(run=cmd_serve)


def _simulate_parser(s: argparse.ArgumentParser) -> None:
    s.add_argument("pattern", nargs="?", help="pattern JSON file (default: the built-in example, the maximal "
                                              "jump from the typical squat)")
    _squat_option(s, None, "the squat the file records, else 100")
    s.add_argument("--landing", action=argparse.BooleanOptionalAction, default=None,
                   help=LANDING_HELP + " (default: as the file records it; --no-landing: push-off and flight only)")
    s.add_argument("--duration", type=_number("--duration", 0.0, MAX_DURATION_S, " s", lo_open=True),
                   default=None, help=f"simulated time in s (default {DEFAULT_DURATION_S:g}; a countermovement "
                                      f"jump's {CMJ_DURATION_S:g})")
    _output_options(s)
    s.set_defaults(run=cmd_simulate)


def _optimize_parser(o: argparse.ArgumentParser) -> None:
    _squat_option(o, None, "100")
    _motion_options(o)
    _height_option(o, 100.0)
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
