"""Campaign benchmark (issue 9): the three methods on 20 random 10-task layouts, targets checked.

    python benchmarks/campaign.py [--count 20] [--dask local:2] --out out/campaign.json [--plot P]

Runs (or resumes: layouts already in --out are not run again, so the output of
`mission campaign --tasks 10 --obstacles 3 --count 20 --seed 0 --no-store --out F` serves) the
campaign without a leg store, prints its table and checks, over the layouts finished:
    - evolution fine reward >= the exhaustive tensor's on the median layout,
    - evolution fine reward >= 98 % of the tensor's on every layout,
    - evolution solves <= 15 % of the tensor's on the median layout.
"""

from __future__ import annotations

import argparse
import sys

import numpy as np

from mission.execution.campaign import CampaignSpec, format_summary, plot_campaign, run_campaign
from mission.execution.executor import make_executor


def check(label: str, ok: bool, detail: str) -> None:
    print(f"  [{'PASS' if ok else 'MISS'}] {label}: {detail}")


def targets(data: dict) -> None:
    pairs = [(lay["methods"]["evolution"], lay["methods"]["tensor"]) for lay in data["layouts"]]
    reward = np.array([e["fine_reward"] / t["fine_reward"] for e, t in pairs])
    solves = np.array([e["solves"] / t["solves"] for e, t in pairs])
    print(f"\ntargets (issue 9), over {len(pairs)} layouts:")
    check(
        "evolution reward >= tensor's on the median layout",
        np.median(reward) >= 1.0,
        f"median {100 * np.median(reward):.2f} %",
    )
    worst = int(np.argmin(reward))
    check(
        "evolution reward >= 98 % of tensor's on every layout",
        reward.min() >= 0.98,
        f"min {100 * reward.min():.2f} % (layout {data['layouts'][worst]['index']}); "
        f"{int((reward < 0.98).sum())} layouts below 98 %",
    )
    check(
        "evolution solves <= 15 % of tensor's (median)",
        np.median(solves) <= 0.15,
        f"median {100 * np.median(solves):.1f} %, max {100 * solves.max():.1f} %",
    )
    print(
        "  per layout (index: evolution/tensor reward %, solves %): "
        + ", ".join(
            f"{lay['index']}: {100 * r:.1f}/{100 * s:.1f}"
            for lay, r, s in zip(data["layouts"], reward, solves)
        )
    )


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tasks", type=int, default=10)
    parser.add_argument("--obstacles", type=int, default=3)
    parser.add_argument("--count", type=int, default=20)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--dask", default="local:2", help="Dask spec (default local:2)")
    parser.add_argument("--out", required=True, help="campaign JSON (resumed if present)")
    parser.add_argument("--plot", help="box plots (PNG)")
    args = parser.parse_args(argv)
    spec = CampaignSpec(
        tasks=args.tasks, obstacles=args.obstacles, count=args.count, seed=args.seed
    )
    executor = make_executor(dask=args.dask)
    try:
        data = run_campaign(spec, args.out, executor=executor, progress=True)
    finally:
        executor.close()
    print(format_summary(data))
    targets(data)
    if args.plot:
        print(f"wrote {plot_campaign(data, args.plot)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
