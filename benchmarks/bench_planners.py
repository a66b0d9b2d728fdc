"""Benchmark: every planner, 20 seeded runs, on paper-fig3, the narrow passage and clutter.

For each scene and planner it prints the success rate (solved with a certified path), the
median and 90th-percentile planning time, the median path length (the paper's metric) and its
ratio to the optimal reference measured in the same run, and the number of paths reported valid
that an independent dense check (shapely at every 0.002 rad along the path) rejects. The last
line is one JSON object with the same figures.

The OMPL planners run twice: with the certified motion check while they plan (the default of
`planners.plan`), and with OMPL's own sampled motion check as the baseline, so that the table
shows what certifying each motion costs in time and gains in success.

Then the plain-OMPL baseline, in the same run: RRTConnect and PRM as a user would write them
(`plain_ompl`: a shapely validity checker, OMPL's own motion check, in this process, no
simplification), against `plan(...)` (certified motions, the seed contract, simplified, the
path certified again), both timed by the wall clock of the whole call, alternating call by
call, with the share of paths that pass the certified check.

Targets: RRTConnect median planning time at most 20 ms on paper-fig3; Bug1 and the optimal
reference at most 100 ms each on a 512 x 512 map; no planner ever reports a path as valid that
the dense check rejects; `plan(...)` for RRTConnect, wall clock per call, median, at most 0.5
times the plain baseline's on each scene, every path certified; PRM's success in the narrow
passage within 1 s at least the plain baseline's.

Run: ``python benchmarks/bench_planners.py [--runs 20] [--planners bug1,rrtconnect,...]
[--motion-checks certified,sampled]``
"""

from __future__ import annotations

import argparse
import json
import platform
import statistics
import time

import numpy as np
import shapely

from cspace_assist import load_scene
from cspace_assist.core.arm import joints_from_config
from cspace_assist.core.collision import are_free, path_is_free
from cspace_assist.core.torus import unwrap_path
from planners import MOTION_CHECKS, OMPL_PLANNERS, PLANNERS, plan

SCENES = ("paper-fig3", "narrow-passage", "cluttered")
DENSE_STEP = 0.002


def dense_free(scene, path: np.ndarray) -> bool:
    """Independent check: the exact point test at every DENSE_STEP along the path."""
    for a, b in zip(path[:-1], path[1:], strict=True):
        n = max(2, int(np.ceil(np.abs(b - a).max() / DENSE_STEP)) + 1)
        if not are_free(scene, a + np.linspace(0, 1, n)[:, None] * (b - a)).all():
            return False
    return True


def plain_ompl(scene, planner: str, time_limit: float) -> np.ndarray | None:
    """Plan as a user would with plain OMPL: SO2 x SO2, shapely checker, OMPL's motion check.

    Returns the solution path (unwrapped from the start) or None.
    """
    from ompl import base as ob
    from ompl import geometric as og

    union = scene.obstacle_union

    def is_valid(state) -> bool:
        q = np.array([state[0].value, state[1].value])
        return not shapely.intersects(shapely.LineString(joints_from_config(scene.arm, q)),
                                      union)

    space = ob.CompoundStateSpace()
    for _ in range(2):
        space.addSubspace(ob.SO2StateSpace(), 1.0)
    setup = og.SimpleSetup(space)
    setup.setStateValidityChecker(is_valid)
    start, goal = space.allocState(), space.allocState()
    for state, q in ((start, scene.start.config), (goal, scene.target.config)):
        for k in range(2):
            state[k].value = float(q[k])
        space.enforceBounds(state)
    setup.setStartAndGoalStates(start, goal)
    setup.setPlanner(getattr(og, OMPL_PLANNERS[planner])(setup.getSpaceInformation()))
    setup.solve(time_limit)
    if not setup.haveExactSolutionPath():
        return None
    path = setup.getSolutionPath()
    qs = np.array([[path.getState(i)[k].value for k in range(2)]
                   for i in range(path.getStateCount())])
    return unwrap_path(np.concatenate([scene.start.config[None], qs[1:]]))


def against_plain(runs: int, time_limit: float) -> list[dict]:
    """Time plan(...) and plain OMPL, wall clock per call, RRTConnect and PRM, per scene."""
    from ompl import util as ou

    ou.setLogLevel(ou.LogLevel.LOG_NONE)
    ou.RNG.setSeed(1)  # a user seeds once; OMPL takes no other seed in this process
    rows = []
    for scene_name in SCENES:
        scene = load_scene(scene_name)
        for name in ("rrtconnect", "prm"):
            walls = {"plan": [], "plain": []}
            solved, certified = dict.fromkeys(walls, 0), dict.fromkeys(walls, 0)
            for seed in range(runs):
                for how in walls:  # alternating, so that both meet the machine as it is
                    began = time.perf_counter()
                    if how == "plan":
                        result = plan(scene, name, seed=seed, time_limit=time_limit)
                        path = result.path if result.status == "solved" else None
                    else:
                        path = plain_ompl(scene, name, time_limit)
                    walls[how].append(1000 * (time.perf_counter() - began))
                    if path is not None and len(path):
                        solved[how] += 1
                        certified[how] += path_is_free(scene, path)
            for how, times in walls.items():
                rows.append({"scene": scene_name, "planner": name, "how": how, "runs": runs,
                             "wall_median_ms": round(statistics.median(times), 2),
                             "solved": solved[how] / runs,
                             "certified_share": certified[how] / solved[how] if solved[how]
                             else float("nan")})
    return rows


def percentile(values: list[float], q: float) -> float:
    return float(np.percentile(values, q)) if values else float("nan")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=20)
    parser.add_argument("--planners", default=",".join(PLANNERS))
    parser.add_argument("--time-limit", type=float, default=1.0)
    parser.add_argument("--motion-checks", default=",".join(MOTION_CHECKS),
                        help="for the OMPL planners; the first is the one the targets judge")
    parser.add_argument("--no-plain", action="store_true",
                        help="leave out the plain-OMPL baseline")
    args = parser.parse_args()
    names = [n for n in args.planners.split(",") if n]
    motion_checks = [m for m in args.motion_checks.split(",") if m]
    variants = [(name, motion) for name in names
                for motion in (motion_checks if name in OMPL_PLANNERS else ["-"])]

    rows = []
    print(f"{'scene':>15} {'planner':>18} {'motions':>9} {'success':>8} {'median ms':>10} "
          f"{'p90 ms':>8} {'length':>8} {'ratio':>6} {'false valid':>11}")
    for scene_name in SCENES:
        scene = load_scene(scene_name)
        optimum = plan(scene, "optimal").path_length
        for name, motion in variants:
            times, lengths, successes, false_valid = [], [], 0, 0
            for seed in range(args.runs):
                options = {"motion_check": motion} if motion != "-" else {}
                result = plan(scene, name, **PLANNERS[name].pick(
                    seed=seed, time_limit=args.time_limit, **options))
                times.append(1000 * result.planning_time)
                if result.valid and not dense_free(scene, result.path):
                    false_valid += 1
                if result.succeeded:
                    successes += 1
                    lengths.append(result.path_length)
            median_length = statistics.median(lengths) if lengths else float("nan")
            row = {"scene": scene_name, "planner": name, "motion_check": motion,
                   "runs": args.runs,
                   "success_rate": successes / args.runs,
                   "median_ms": round(statistics.median(times), 2),
                   "p90_ms": round(percentile(times, 90), 2),
                   "median_length": round(median_length, 4),
                   "ratio_to_optimum": round(median_length / optimum, 3),
                   "false_valid": false_valid}
            rows.append(row)
            print(f"{scene_name:>15} {name:>18} {motion:>9} {row['success_rate']:>8.0%} "
                  f"{row['median_ms']:>10.1f} {row['p90_ms']:>8.1f} {median_length:>8.3f} "
                  f"{row['ratio_to_optimum']:>6.2f} {false_valid:>11}")

    def median_ms(scene_name: str, name: str) -> float:
        judged = ("-", motion_checks[0] if motion_checks else "-")
        return next((r["median_ms"] for r in rows if r["scene"] == scene_name
                     and r["planner"] == name and r["motion_check"] in judged), float("nan"))

    plain = against_plain(args.runs, args.time_limit) if not args.no_plain else []
    if plain:
        print(f"\n{'scene':>15} {'planner':>11} {'how':>6} {'wall ms':>8} {'solved':>7} "
              f"{'certified':>10} {'ratio':>6}")
        for r in plain:
            base = next(p for p in plain if p["scene"] == r["scene"]
                        and p["planner"] == r["planner"] and p["how"] == "plain")
            r["ratio_to_plain"] = round(r["wall_median_ms"] / base["wall_median_ms"], 3)
            print(f"{r['scene']:>15} {r['planner']:>11} {r['how']:>6} "
                  f"{r['wall_median_ms']:>8.1f} {r['solved']:>7.0%} "
                  f"{r['certified_share']:>10.0%} {r['ratio_to_plain']:>6.2f}")

    def plain_row(scene_name: str, name: str, how: str) -> dict:
        return next(r for r in plain if r["scene"] == scene_name and r["planner"] == name
                    and r["how"] == how)

    checks = [  # (target, the planner it judges, met); a planner not run is not judged
        ("rrtconnect_paper_fig3_ms_le_20", "rrtconnect",
         median_ms("paper-fig3", "rrtconnect") <= 20),
        ("bug1_ms_le_100", "bug1", all(median_ms(s, "bug1") <= 100 for s in SCENES)),
        ("optimal_ms_le_100", "optimal", all(median_ms(s, "optimal") <= 100 for s in SCENES)),
        ("no_false_valid", None, all(r["false_valid"] == 0 for r in rows)),
    ]
    if plain:
        checks += [
            ("rrtconnect_wall_le_half_plain_ompl", None, all(
                plain_row(s, "rrtconnect", "plan")["wall_median_ms"]
                <= 0.5 * plain_row(s, "rrtconnect", "plain")["wall_median_ms"] for s in SCENES)),
            ("rrtconnect_every_path_certified", None, all(
                plain_row(s, "rrtconnect", "plan")["certified_share"] == 1 for s in SCENES)),
            ("prm_narrow_success_ge_plain_ompl", None,
             plain_row("narrow-passage", "prm", "plan")["solved"]
             >= plain_row("narrow-passage", "prm", "plain")["solved"]),
        ]
    targets = {target: met for target, judged, met in checks if judged in (None, *names)}
    print("\ntargets: " + ", ".join(f"{k}={'met' if v else 'MISSED'}" for k, v in targets.items()))
    print(json.dumps({"benchmark": "planners", "machine": platform.machine(),
                      "python": platform.python_version(), "time_limit_s": args.time_limit,
                      "rows": rows, "against_plain_ompl": plain, "targets": targets}))


if __name__ == "__main__":
    main()
