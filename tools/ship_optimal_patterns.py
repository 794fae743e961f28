"""Optimizes the patterns shipped in jumpsim/data: the maximal jumps from the 80..130% squats and the
sub-maximal jumps from the typical squat, reproducibly (CMA-ES, fixed seeds and budgets).

    python tools/ship_optimal_patterns.py [--budget 6000] [--seeds 0 1] [--sweep-rounds 4]
        [--dip-seeds 2 3 4] [--dip-budget 10000] [--submax-budget 1000] [--work DIR] [--data DIR]
        [--warm DIR]

The 39-parameter search has many local optima, so one run from one start is not enough:
  1. the typical squat (100%): one run per seed from the naive squat jump; the best is kept;
  2. continuation outwards (100 -> 90 -> 80, 100 -> 110 -> 120 -> 130): each squat is optimized from
     its inner neighbour's best pattern and from the naive start (first seed); the best is kept;
  3. a sweep to a fixed point: each squat is optimized again from each neighbour's best pattern that
     it was not yet started from, round after round (at most --sweep-rounds), until a round improves
     no squat by more than IMPROVEMENT_M of apex; a better neighbour pulls its neighbours along;
  4. second looks, once per --dip-seeds seed with --dip-budget simulations:
     - a dip, a squat whose best jumps lower than both neighbours' (the maximal height should change
       smoothly with the squat): from the inner neighbour's best, the outer neighbour's best and the
       naive start;
     - the two ends of the squat range, which have one neighbour each, so the sweeps help them
       least: from the inner neighbour's best and twice from the naive start;
     then the sweep of step 3 again, so a better second look reaches its neighbours;
  5. sub-maximal jumps from the typical squat at SUBMAXIMAL_PERCENTS of its maximal flight height:
     the least-effort amplitude gains of the maximal pattern just chosen (timing "maximal", never the
     installed package's data; the default effort measure), --submax-budget simulations each.
After a revision of the model, `--warm DIR` continues from the optima of the model before it: steps
1 and 2 are replaced by one run per squat from DIR's maximal pattern of that squat (first seed),
so the new optima inherit the search effort of the old ones; steps 3 and 5 follow as above, and of
step 4 only the dips (the ends' looks came with the old optima; a dip is a local optimum they did
not escape). DIR's name goes into the procedure: name it after the commit its patterns come from.
Every run is a `jumpsim.optimize.optimize` call with a pattern file in --work (checkpointed: an
interrupted run resumes; a finished one is not run again); the winners are written to --data
(atomically) with their provenance plus this procedure, and the typical squat's maximal jump also
as example_pattern.json. Prints one line per run.
"""
from __future__ import annotations

import argparse
import json
from pathlib import Path

from jumpsim.optimize import optimize
from jumpsim.files import atomic_write_json
from jumpsim.optimize.objectives import DEFAULT_EFFORT, MaxHeight
from jumpsim.optimize.starts import NAIVE_LABEL, naive_start, shipped_max_pattern_name
from jumpsim.pattern import Pattern
from jumpsim.pose import start_state

SQUATS_INWARD_FIRST = ((90, 100), (80, 90), (110, 100), (120, 110), (130, 120))  # (squat, inner neighbour)
SUBMAXIMAL_PERCENTS = (50, 75)
IMPROVEMENT_M = 0.001  # apex gain (m) below which a sweep round counts as converged
NAIVE = {"x0": naive_start(), "x0_label": NAIVE_LABEL}  # explicit: optimize's default is a shipped pattern


def run(work: Path, tag: str, **kwargs) -> Path:
    """One optimization into work/TAG.json (skipped if that file exists)."""
    out = work / f"{tag}.json"
    if not out.exists():
        # one run each, no restarts: most start from an optimum to refine it, and the procedure
        # restarts by itself (seeds, neighbours, second looks)
        optimize(out=out, progress=False, restarts=False, **kwargs)
    print(f"{tag}: {json.loads(out.read_text())['description']}", flush=True)
    return out


def pattern(path: Path) -> Pattern:
    return Pattern.from_json(path.read_text())


def ship(run_file: Path, path: Path, procedure: str) -> None:
    """A run's pattern file, its provenance naming the procedure that chose it, into --data."""
    doc = json.loads(run_file.read_text())
    doc["provenance"]["procedure"] = procedure
    atomic_write_json(path, doc)


def score_from(squat: int, run_file: Path) -> float:
    """The maximal-jump objective (lower is better) of a run's pattern from the squat."""
    return float(MaxHeight(start_state(squat))(pattern(run_file).vector()[None])[0])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--budget", type=int, default=6000)
    ap.add_argument("--seeds", type=int, nargs="+", default=[0, 1])
    ap.add_argument("--sweep-rounds", type=int, default=4)
    ap.add_argument("--dip-seeds", type=int, nargs=3, default=[2, 3, 4])
    ap.add_argument("--dip-budget", type=int, default=10000)
    ap.add_argument("--submax-budget", type=int, default=1000)
    ap.add_argument("--work", type=Path, default=Path("optimal_runs"))
    ap.add_argument("--data", type=Path, default=Path(__file__).resolve().parents[1] / "src/jumpsim/data")
    ap.add_argument("--warm", type=Path, help="folder of the previous model's shipped patterns to start from")
    args = ap.parse_args()
    for folder in (args.work, args.data):
        folder.mkdir(parents=True, exist_ok=True)
    procedure = (f"tools/ship_optimal_patterns.py --budget {args.budget} --seeds {' '.join(map(str, args.seeds))} "
                 f"--sweep-rounds {args.sweep_rounds} --dip-seeds {' '.join(map(str, args.dip_seeds))} "
                 f"--dip-budget {args.dip_budget} --submax-budget {args.submax_budget}")
    if args.warm:
        procedure += f" --warm {args.warm.name}"
    best: dict[int, tuple[float, Path]] = {}  # squat -> (score, run file)

    def consider(squat: int, run_file: Path) -> None:
        score = score_from(squat, run_file)
        if squat not in best or score < best[squat][0]:
            best[squat] = (score, run_file)

    started: set[tuple[int, Path]] = set()  # (squat, neighbour's run file it was optimized from)
    if args.warm:
        for squat in (100,) + tuple(sq for sq, _ in SQUATS_INWARD_FIRST):
            name = shipped_max_pattern_name(squat)
            consider(squat, run(args.work, f"max{squat}_warm", squat_percent=squat, seed=args.seeds[0],
                                budget=args.budget, x0=pattern(args.warm / name), x0_label=f"previous model's {name}"))
    else:
        for seed in args.seeds:
            consider(100, run(args.work, f"max100_naive_s{seed}", squat_percent=100, seed=seed, budget=args.budget,
                              **NAIVE))
        for squat, inner in SQUATS_INWARD_FIRST:
            consider(squat, run(args.work, f"max{squat}_naive_s{args.seeds[0]}", squat_percent=squat,
                                seed=args.seeds[0], budget=args.budget, **NAIVE))
            started.add((squat, best[inner][1]))
            consider(squat, run(args.work, f"max{squat}_from{inner}", squat_percent=squat, seed=args.seeds[0],
                                budget=args.budget, x0=pattern(best[inner][1]),
                                x0_label=shipped_max_pattern_name(inner)))
    squats = sorted(best)
    neighbours = {s: [n for n in squats[max(i - 1, 0):i + 2] if n != s] for i, s in enumerate(squats)}

    def sweep_to_fixed_point(first_round: int) -> int:
        """Sweep rounds numbered from first_round (they name the runs); returns the last one."""
        for sweep in range(first_round, first_round + args.sweep_rounds):
            before = {s: best[s][0] for s in squats}
            for squat in squats:
                for other in neighbours[squat]:
                    start = best[other][1]
                    if (squat, start) not in started:
                        started.add((squat, start))
                        consider(squat, run(args.work, f"max{squat}_sweep{sweep}_from{other}",
                                            squat_percent=squat, seed=args.seeds[0], budget=args.budget,
                                            x0=pattern(start), x0_label=shipped_max_pattern_name(other)))
            if all(before[s] - best[s][0] <= IMPROVEMENT_M for s in squats):
                break
        return sweep

    naive = ("naive", NAIVE["x0"], NAIVE["x0_label"])

    def from_best(other: int) -> tuple:
        return f"from{other}", pattern(best[other][1]), shipped_max_pattern_name(other)

    def find_second_looks(ends: bool) -> list:
        """(squat, starts) for the dips (and the two ends); each start a (tag, x0, x0 label)."""
        looks = []
        for i, squat in enumerate(squats):
            lower = squats[i - 1] if i > 0 else None
            upper = squats[i + 1] if i + 1 < len(squats) else None
            inner, outer = (upper, lower) if squat < 100 else (lower, upper)  # inner: nearer the typical squat
            if outer is None:
                if ends:
                    looks.append((squat, [from_best(inner), naive, naive]))
            elif best[squat][0] > max(best[inner][0], best[outer][0]):
                looks.append((squat, [from_best(inner), from_best(outer), naive]))
        return looks

    last_round = sweep_to_fixed_point(1)
    looks = find_second_looks(ends=not args.warm)
    for squat, starts in looks:
        for seed, (tag, x0, label) in zip(args.dip_seeds, starts):
            consider(squat, run(args.work, f"max{squat}_dip_{tag}_s{seed}", squat_percent=squat, seed=seed,
                                budget=args.dip_budget, x0=x0, x0_label=label))
    if looks:
        sweep_to_fixed_point(last_round + 1)
    for squat in squats:
        ship(best[squat][1], args.data / shipped_max_pattern_name(squat), procedure)
        print(f"shipped {shipped_max_pattern_name(squat)}: score {best[squat][0]:.4f} from {best[squat][1].name}")
    ship(best[100][1], args.data / "example_pattern.json", procedure)
    flight = json.loads(best[100][1].read_text())["provenance"]["flight_height_m"]
    for percent in SUBMAXIMAL_PERCENTS:
        # named after its effort measure and the maximal run it scales, so a cached one is never
        # reused for another
        run_file = run(args.work, f"sub100_h{percent}_{DEFAULT_EFFORT}_program_{best[100][1].stem}", squat_percent=100,
                       height_percent=percent, seed=args.seeds[0], budget=args.submax_budget, max_height_m=flight,
                       x0=pattern(best[100][1]), x0_label=shipped_max_pattern_name(100))
        name = f"target_height_squat100_height{percent}.json"
        ship(run_file, args.data / name, procedure)
        print(f"shipped {name}")


if __name__ == "__main__":
    main()
