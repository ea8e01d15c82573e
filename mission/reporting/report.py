"""The planning report: every parameter in force, and per method its plan, numbers and fine legs.

    {"scenario": {...}, "model_sha256": the spacecraft model's digest (its file and includes),
     "software": {"spacecraft-missions", "drake", "numpy", "python"} (their versions),
     "methods": {"nontensor" | "tensor" | "evolution": {
         "order", "sequence", "fine_reward", "predicted_reward", "solves", "store_hits", "iterations",
         "wall_s", "deviations", "prediction_sources",
         "legs": [{"from", "to", "success", "toa", "cost", "reward", "status", "iterations",
                   "wall_s", "guess", "refinements", "check", "t", "q", "v", "u"}, ...],
         "history": [{"iteration", "sequence", "predicted_reward", "fine_reward", "fine_legs",
                      "beyond_xi", "requested", "refinements", "new_solves", "request_solves",
                      "fine_solves", "cumulative_solves", "wall_s", "optimistic_reward",
                      "wide_bound", "optimism", "candidates", "model_legs", "stop"}, ...]
                      (evolution only),
         "model_error": {...}  (the learned estimate's held-out errors, evolution only)}},
     "comparison": {"evolution_reward_fraction", "evolution_solves_fraction" (over the tensor's),
                    "evolution_time_ratio_to_nontensor" (wall), each where both methods ran
                    and the divisor is not 0}}

Wall times, and how many legs were read from the leg store (`store_hits`), are the only fields
that differ between two runs of the same scenario and seed.
"""

from __future__ import annotations

from mission.planning.plan_identity import plan_mismatch
from mission.planning.planner import MissionPlan
from mission.reporting.versions import software_versions
from mission.scenario.types import Scenario
from mission.vehicles.models import spacecraft_digest
from mission.wording import counted


def plan_summary(plan: MissionPlan) -> dict:
    """A plan's sequence and figures (rewards, solves, iterations, wall time), as in reports and
    campaigns."""
    return {
        "sequence": list(plan.sequence),
        "fine_reward": plan.fine_reward,
        "predicted_reward": plan.predicted_reward,
        "solves": plan.solves,
        "store_hits": plan.store_hits,
        "iterations": plan.iterations,
        "wall_s": plan.wall_s,
    }


def plan_to_dict(plan: MissionPlan) -> dict:
    """A plan in full: its summary, the predictions' deviations and sources, the fine legs and,
    for the evolution, its history."""
    origins = [0, *plan.sequence[:-1]]
    legs = [
        {"from": origin, "to": target, "success": leg.success, **leg.to_dict()}
        for origin, target, leg in zip(origins, plan.sequence, plan.legs)
    ]
    return {
        "order": plan.order,
        **plan_summary(plan),
        "deviations": plan.deviations,
        "prediction_sources": plan.sources,
        "legs": legs,
        **({"history": [record.to_dict() for record in plan.history]} if plan.history else {}),
        **({"model_error": plan.model_error} if plan.model_error else {}),
    }


def check_plans_of(scenario: Scenario, plans: dict[str, MissionPlan]) -> None:
    """Each plan is of `scenario`'s tasks, vehicle and start (`plan_mismatch`), else ValueError
    naming the method: a report or a figure must not label one scenario's plans with another's
    name."""
    for method, plan in plans.items():
        mismatch = plan_mismatch(plan, scenario, all_tasks=False, from_start=True)
        if mismatch:
            raise ValueError(f"plans[{method!r}]: {mismatch}")


def comparison(plans: dict[str, MissionPlan]) -> dict:
    """Evolution's reward and solves as fractions of the exhaustive tensor's, when both ran."""
    out = {}
    if "evolution" in plans and "tensor" in plans:
        evolution, tensor = plans["evolution"], plans["tensor"]
        if tensor.fine_reward > 0 and tensor.solves > 0:  # (a tensor that failed: no ratio)
            out["evolution_reward_fraction"] = evolution.fine_reward / tensor.fine_reward
            out["evolution_solves_fraction"] = evolution.solves / tensor.solves
    if "evolution" in plans and "nontensor" in plans and plans["nontensor"].wall_s > 0:
        out["evolution_time_ratio_to_nontensor"] = (
            plans["evolution"].wall_s / plans["nontensor"].wall_s
        )
    return out


def make_report(scenario: Scenario, plans: dict[str, MissionPlan]) -> dict:
    """The report's data (see the module); ValueError for a plan of another scenario."""
    check_plans_of(scenario, plans)
    return {
        "scenario": scenario.to_dict(),
        # the model file's content: a saved plan is not flown on a model edited since
        "model_sha256": spacecraft_digest(scenario.spacecraft),
        "software": software_versions(),  # what made the numbers, for a comparison months later
        "methods": {name: plan_to_dict(plan) for name, plan in plans.items()},
        "comparison": comparison(plans),
    }


def format_table(plans: dict[str, MissionPlan]) -> str:
    """The paper's table: method, fine reward, predicted reward, solves, iterations, wall time."""
    header = f"{'method':<10} {'fine reward':>12} {'predicted':>10} {'solves':>7} {'iter':>5} {'wall [s]':>9}  sequence"
    lines = [header, "-" * len(header)]
    for name, plan in plans.items():
        sequence = " ".join(map(str, plan.sequence))
        failed = sum(not leg.success for leg in plan.legs)
        if failed:  # its fine reward is of the legs flown (the warnings below name them)
            sequence += f"  (incomplete: {counted(failed, 'leg')} failed)"
        lines.append(
            f"{name:<10} {plan.fine_reward:>12.3f} {plan.predicted_reward:>10.3f} "
            f"{plan.solves:>7d} {plan.iterations:>5d} {plan.wall_s:>9.1f}  {sequence}"
        )
    ratios = comparison(plans)
    if "evolution_reward_fraction" in ratios:
        lines.append(
            f"evolution / tensor: reward {100 * ratios['evolution_reward_fraction']:.1f} %, "
            f"solves {100 * ratios['evolution_solves_fraction']:.1f} %"
        )
    if "evolution_time_ratio_to_nontensor" in ratios:
        read = {n: p.store_hits for n, p in plans.items() if getattr(p, "store_hits", 0)}
        caveat = (  # the legs it read cost it nothing: the ratio is of this store's state
            f" (legs from the leg store: {', '.join(f'{n} {k}' for n, k in read.items())}; "
            "--no-store for cold times)"
            if read
            else ""
        )
        lines.append(
            f"evolution / nontensor wall time: {ratios['evolution_time_ratio_to_nontensor']:.2f}x"
            + caveat
        )
    for name, plan in plans.items():
        for origin, target, leg in zip([0, *plan.sequence[:-1]], plan.sequence, plan.legs):
            if not leg.success:
                lines.append(f"warning: {name} leg {origin} -> {target} failed ({leg.status})")
    return "\n".join(lines)


def format_history(plan: MissionPlan) -> str:
    """The evolution's iterations as a table (one row per iteration, `mission plan -v`): the
    paper's loop with its requests, or the guided loop with its optimistic bound and stop.

    Raises:
        ValueError: a plan without a history (another method's, or one read back with
            load_plan), as `plot_convergence` does: an empty table would say nothing.
    """
    if not getattr(plan, "history", None):
        raise ValueError(
            f"plan: no history to print (only the evolution's plan has one; this is the "
            f"{getattr(plan, 'method', '?')} method's)"
        )
    if plan.model_error is not None:
        return _format_guided_history(plan)
    header = (
        f"{'iter':>4} {'predicted':>10} {'fine':>9} {'legs':>4} {'>xi':>3} {'req':>3} "
        f"{'ref':>3} {'new':>4} {'(req':>4} {'fine)':>5} {'total':>5} {'wall [s]':>8}  sequence"
    )
    lines = [header, "-" * len(header)]
    for r in plan.history:
        fine = f"{r.fine_reward:9.3f}" if r.fine_reward is not None else f"{'-':>9}"
        lines.append(
            f"{r.iteration:>4d} {r.predicted_reward:>10.3f} {fine} {r.fine_legs:>4d} "
            f"{r.beyond_xi:>3d} {r.requested:>3d} {r.refinements:>3d} {r.new_solves:>4d} "
            f"{r.request_solves:>4d} {r.fine_solves:>5d} {r.cumulative_solves:>5d} "
            f"{r.wall_s:>8.1f}  {' '.join(map(str, r.sequence))}"
        )
    return "\n".join(lines)


def _format_guided_history(plan: MissionPlan) -> str:
    header = (
        f"{'iter':>4} {'bound':>9} {'k':>4} {'predicted':>10} {'fine':>9} {'plans':>5} {'legs':>4} "
        f"{'>xi':>3} {'new':>4} {'total':>5} {'model':>5} {'wall [s]':>8} {'stop':>6}  sequence"
    )
    lines = [header, "-" * len(header)]
    for r in plan.history:
        fine = f"{r.fine_reward:9.3f}" if r.fine_reward is not None else f"{'-':>9}"
        bound = f"{r.optimistic_reward:.3f}" + ("*" if r.wide_bound else "")
        k = f"{r.optimism:g}" if r.optimism is not None else "-"
        lines.append(
            f"{r.iteration:>4d} {bound:>9} {k:>4} {r.predicted_reward:>10.3f} {fine} "
            f"{r.candidates:>5d} {r.fine_legs:>4d} {r.beyond_xi:>3d} {r.new_solves:>4d} "
            f"{r.cumulative_solves:>5d} {r.model_legs:>5d} {r.wall_s:>8.1f} {r.stop or '-':>6}  "
            f"{' '.join(map(str, r.sequence))}"
        )
    if any(r.wide_bound for r in plan.history):
        lines.append(
            "* the wide bound (context legs with the TOA spread across histories): the narrow "
            "one was reached (docs/method.md 5.6)"
        )
    ks = {r.optimism for r in plan.history if r.optimism is not None}
    if len(ks) > 1:
        lines.append(
            f"k: the look's optimism, planner.optimism = {min(ks):g} doubled where a bound was "
            "reached below planner.widen_below solves per task (docs/method.md 5.6)"
        )
    for kind, errors in plan.model_error.items():
        if kind != "scales":
            lines.append(
                f"model, {kind} predictions: {counted(errors['legs'], 'leg')} held out, TOA error "
                f"{errors['toa_mae']:.3f} s (mean abs), {100 * errors['within_1_sigma']:.0f} % "
                f"within 1 sigma, {100 * errors['within_2_sigma']:.0f} % within 2"
            )
    return "\n".join(lines)
