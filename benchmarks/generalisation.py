"""Generalisation benchmark (issue 15): every method on seeded layouts chosen before any tuning.

    python benchmarks/generalisation.py --out-dir out/generalisation [--planner-workers 2]
        [--planar-seed 7001 --planar-count 20 --planar-tasks 10]
        [--spatial-seed 7101 --spatial-count 8 --spatial-tasks 8] [--obstacles 3] [--speedup N]
        [--planar-reference R] [--spatial-reference R] [--dask local:2]

The defaults are the held-out layouts: planar seeds 7001-7020 with M = 10 and spatial seeds
7101-7108 with M = 8, three obstacles each. They were fixed before the planner was tuned and must
never be used for tuning (nor run while tuning: develop on other seeds, e.g. --planar-seed 0).
Each part is a campaign (`mission.execution.campaign`, resumable: `<out-dir>/planar.json`,
`<out-dir>/spatial.json`) of the non-tensor method, the exhaustive tensor and the evolution,
K = 2, cold (no leg store). For each vehicle it prints the campaign's distributions, the per-layout
evolution / tensor reward and solve ratios and walls, and the issue's targets
(benchmarks/campaign.py); a count of 0 skips that vehicle. The exit status is 1 when a target
is missed (benchmarks/arguments.py).
"""

from __future__ import annotations

import sys
from pathlib import Path

from arguments import (
    dask_spec,
    exit_status,
    non_negative_int,
    path_argument,
    positive_int,
    script_parser,
)
from campaign import load, read_reference, report, run, speedup

from mission.cli.common import fail
from mission.cli.interrupts import run_script
from mission.execution.campaign import CampaignSpec, draw_layouts

HELD_OUT = {"planar": (7001, 20, 10), "spatial": (7101, 8, 8)}  # seed, count, tasks


def main(argv=None) -> int:
    parser = script_parser(__doc__)
    for vehicle, (seed, count, tasks) in HELD_OUT.items():
        parser.add_argument(f"--{vehicle}-seed", type=non_negative_int, default=seed)
        parser.add_argument(
            f"--{vehicle}-count", type=non_negative_int, default=count, help="0 skips it"
        )
        parser.add_argument(f"--{vehicle}-tasks", type=positive_int, default=tasks)
        parser.add_argument(
            f"--{vehicle}-reference", help="campaign JSON with the tensor's plans (not re-run)"
        )
    parser.add_argument("--obstacles", type=non_negative_int, default=3)
    parser.add_argument("--planner-workers", type=positive_int, default=1)
    parser.add_argument("--dask", type=dask_spec, help="run the layouts on Dask (e.g. local:2)")
    parser.add_argument("--speedup", type=non_negative_int, default=0, metavar="N")
    parser.add_argument(
        "--out-dir", required=True, type=path_argument, help="campaign JSONs (resumed if present)"
    )
    args = parser.parse_args(argv)
    specs = {
        vehicle: CampaignSpec(
            tasks=getattr(args, f"{vehicle}_tasks"),
            obstacles=args.obstacles,
            count=getattr(args, f"{vehicle}_count"),
            seed=getattr(args, f"{vehicle}_seed"),
            vehicle=vehicle,
        )
        for vehicle in HELD_OUT
        if getattr(args, f"{vehicle}_count") >= 1  # 0 skips the vehicle
    }
    if not specs:
        parser.error("--planar-count and --spatial-count are both 0: nothing to run")
    for spec in specs.values():  # every layout of both parts drawn before the first one runs
        draw_layouts(spec, range(spec.count))
    references = {  # read before any campaign runs: a bad path is one line at once
        vehicle: read_reference(path, spec, f"--{vehicle}-reference")
        for vehicle, spec in specs.items()
        if (path := getattr(args, f"{vehicle}_reference"))
    }
    try:
        Path(args.out_dir).mkdir(parents=True, exist_ok=True)
    except OSError as error:
        fail(f"--out-dir {args.out_dir}: cannot create the folder ({error.strerror or error})")
    ok = True
    for vehicle, spec in specs.items():
        held_out = (spec.seed, spec.count, spec.tasks) == HELD_OUT[vehicle]
        print(
            f"\n=== {vehicle}: seeds {spec.seed}..{spec.seed + spec.count - 1}, M = "
            f"{spec.tasks}{' (the held-out set)' if held_out else ''}; {load()}",
            flush=True,
        )
        args.out = str(Path(args.out_dir) / f"{vehicle}.json")
        args.reference = getattr(args, f"{vehicle}_reference")
        data = run(spec, args, references.get(vehicle))
        speedups = speedup(spec, args.speedup) if args.speedup else []
        print(f"finished {vehicle}, {load()}")
        ok &= report(data, vehicle, speedups)
    return exit_status(ok)


if __name__ == "__main__":
    sys.exit(run_script(main))
