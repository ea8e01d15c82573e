"""Planning figures: the vehicle's trajectory panels (planar top view, spatial three views)."""

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

from mission.reporting.plots import TRAJECTORY_PANELS, plot_planning
from mission.scenario.loading import load_scenario
from tests.fake_legs import FakePlanner  # noqa: E402


def fake_plans(scenario, sequences):
    plans = {}
    for method, sequence in sequences.items():
        plan = FakePlanner(scenario, sequence).plan()
        plan.solves, plan.wall_s, plan.order = 4, 1.0, 1
        plans[method] = plan
    return plans


@pytest.fixture(scope="module")
def debris3d():
    return load_scenario("debris3d")


def test_spatial_panels_are_three_orthographic_views_per_method(debris3d):
    plans = fake_plans(debris3d, {"nontensor": [6, 1], "evolution": [7, 2]})
    draw, ratios, height = TRAJECTORY_PANELS["spatial"]
    fig = plt.figure(figsize=(10, height))
    grid = fig.add_gridspec(len(ratios) + 1, 3, height_ratios=[*ratios, 1])
    draw(fig, grid, debris3d, plans)
    axes = fig.axes
    assert len(axes) == 3 * len(plans)
    labels = [(ax.get_xlabel(), ax.get_ylabel()) for ax in axes]
    assert labels.count(("x [m]", "y [m]")) == labels.count(("x [m]", "z [m]")) == 2
    assert labels.count(("y [m]", "z [m]")) == 2
    keep_out = debris3d.keep_out_radius(debris3d.obstacles[2])
    for ax in axes:
        radii = sorted({round(p.get_radius(), 6) for p in ax.patches if hasattr(p, "get_radius")})
        assert round(keep_out, 6) in radii and round(debris3d.obstacles[2].radius, 6) in radii
    # The x-z view of the first method draws its first leg at the leg's own x and z.
    leg = plans["nontensor"].legs[0]
    x_z = next(ax for ax in axes if ax.get_ylabel() == "z [m]" and ax.get_xlabel() == "x [m]")
    line = x_z.lines[-len(plans["nontensor"].legs)]
    np.testing.assert_allclose(line.get_xydata()[-1], leg.q[-1, [0, 2]])
    plt.close(fig)


@pytest.mark.parametrize("scenario_name, sequence", [("debris3d", [6, 1]), ("table1", [5, 3])])
def test_plot_planning_writes_the_figure_for_either_vehicle(scenario_name, sequence, tmp_path):
    scenario = load_scenario(scenario_name)
    plans = fake_plans(scenario, {"tensor": sequence, "evolution": sequence[::-1]})
    path = plot_planning(scenario, plans, tmp_path / "plan.png")
    assert path.exists() and path.stat().st_size > 20_000


def test_the_figures_leave_pyplots_backend_and_figures_alone(tmp_path):
    """A notebook's inline backend stays its own: the figures are drawn without pyplot."""
    from mission.reporting.plots import plot_convergence

    scenario = load_scenario("table1")
    plans = fake_plans(scenario, {"evolution": [5, 3]})
    before, open_figures = matplotlib.get_backend(), plt.get_fignums()
    matplotlib.use("svg")
    try:
        plot_planning(scenario, plans, tmp_path / "plan.png")
        assert matplotlib.get_backend() == "svg" and plt.get_fignums() == open_figures
        with pytest.raises(ValueError, match="plan: no history to draw"):
            plot_convergence(plans["evolution"], tmp_path / "convergence.png")
        assert not (tmp_path / "convergence.png").exists()
    finally:
        matplotlib.use(before)


@pytest.mark.parametrize("name", ["plan.txt", "plan", "plan.pgf"])  # pgf: LaTeX writes it
def test_a_figure_path_of_no_figure_format_is_one_error(name, tmp_path):
    from mission.errors import OutputError

    scenario = load_scenario("table1")
    plans = fake_plans(scenario, {"evolution": [5, 3]})
    with pytest.raises(OutputError, match="name a figure file by its format's suffix"):
        plot_planning(scenario, plans, tmp_path / name)
    assert list(tmp_path.iterdir()) == []


def test_a_plan_of_another_vehicle_is_neither_drawn_nor_reported(tmp_path):
    """table1's planar plan under debris3d's name: refused, not mislabelled or an IndexError."""
    from mission.reporting.report import make_report

    plans = fake_plans(load_scenario("table1"), {"evolution": [5, 3]})
    debris3d = load_scenario("debris3d")
    message = r"plans\['evolution'\]: plan: its legs have 3 coordinates, the spatial vehicle"
    with pytest.raises(ValueError, match=message):
        plot_planning(debris3d, plans, tmp_path / "p.png")
    with pytest.raises(ValueError, match=message):
        make_report(debris3d, plans)
    assert not (tmp_path / "p.png").exists()


def test_a_plan_of_another_layout_with_the_same_task_ids_is_refused(tmp_path):
    """Another layout of the same vehicle and ids: its legs go elsewhere, so the report and the
    figure would draw them beside this layout's tasks."""
    from mission.reporting.report import check_plans_of, make_report
    from mission.scenario.types import Task

    table1 = load_scenario("table1")
    plans = fake_plans(table1, {"evolution": [5, 3]})
    moved = table1.replace(
        tasks=[Task(t.id, [t.position[0], t.position[1] + 0.05]) for t in table1.tasks]
    )
    message = r"plans\['evolution'\]: plan: its leg to task 5 goes to .* a plan of another layout"
    with pytest.raises(ValueError, match=message):
        make_report(moved, plans)
    with pytest.raises(ValueError, match=message):
        plot_planning(moved, plans, tmp_path / "p.png")
    assert not (tmp_path / "p.png").exists()
    check_plans_of(table1, plans)  # its own layout's: accepted


def test_a_plan_from_another_start_is_refused(tmp_path):
    """The same tasks from another start: its first leg starts elsewhere, so a report of it
    would not load back, and a closed loop would replan at once."""
    from diagrams.builder import make_mission_diagram
    from mission.reporting.report import check_plans_of, make_report

    table1 = load_scenario("table1")
    plans = fake_plans(table1, {"evolution": table1.task_ids})
    elsewhere = table1.replace(start={"position": [0.2, 0.3], "attitude": 1.0})
    message = r"plan: starts at q = \[.*\], where 'table1' starts at q = \[0.2, 0.3, 1.0\]"
    with pytest.raises(ValueError, match=r"plans\['evolution'\]: " + message):
        make_report(elsewhere, plans)
    with pytest.raises(ValueError, match=message):
        plot_planning(elsewhere, plans, tmp_path / "p.png")
    with pytest.raises(ValueError, match=message):
        make_mission_diagram(elsewhere, plan=plans["evolution"], planner=None)
    assert not (tmp_path / "p.png").exists()
    check_plans_of(table1, plans)  # from its own start: accepted


def test_no_plan_is_named_as_such():
    from diagrams.builder import make_mission_diagram

    table1 = load_scenario("table1")
    with pytest.raises(TypeError, match="plan: expected a MissionPlan, got NoneType"):
        make_mission_diagram(table1, plan=None, planner=None)


def test_the_convergence_figures_solve_axes_count_in_whole_solves():
    """Two iterations of 1 and 2 solves: matplotlib's default ticks would be 0.25 apart."""
    from matplotlib.figure import Figure

    from mission.planning.evolution import IterationRecord
    from mission.reporting.plots import _draw_convergence_solves

    history = [
        IterationRecord(i, [5, 3], 100.0, None, 1, 0, 0, 0, i, 0, i, c, 0.1 * i)
        for i, c in ((1, 1), (2, 3))
    ]
    fig = Figure()
    bottom = fig.subplots()
    _draw_convergence_solves(bottom, history)
    fig.canvas.draw()
    for axis in fig.axes:  # the bars' axis and the cumulative count's twin
        ticks = [t for t in axis.get_yticks() if axis.get_ylim()[0] <= t <= axis.get_ylim()[1]]
        assert len(ticks) >= 2 and all(float(t).is_integer() for t in ticks)


def test_the_table_marks_a_plan_with_a_failed_leg_incomplete():
    """Its fine reward is of the legs flown: the row says so, not only the warning below."""
    import dataclasses

    from mission.reporting.report import format_table

    plans = fake_plans(load_scenario("table1"), {"evolution": [5, 3]})
    plan = plans["evolution"]
    plan.predicted_reward, plan.iterations = 100.0, 1
    rows = format_table(plans).splitlines()
    assert rows[2].endswith("5 3") and not any("failed" in row for row in rows)
    plan.legs[1] = dataclasses.replace(plan.legs[1], success=False, status="Local_infeasibility")
    rows = format_table(plans).splitlines()
    assert rows[2].endswith("5 3  (incomplete: 1 leg failed)")
    assert rows[-1] == "warning: evolution leg 5 -> 3 failed (Local_infeasibility)"


def test_a_history_of_a_plan_without_one_is_refused_not_an_empty_table():
    from mission.reporting.report import format_history

    plans = fake_plans(load_scenario("table1"), {"tensor": [5, 3]})
    plans["tensor"].method, plans["tensor"].history = "tensor", []
    with pytest.raises(ValueError, match="no history to print .* the tensor method's"):
        format_history(plans["tensor"])


def test_a_plans_repr_is_a_summary_not_its_samples():
    """A notebook cell ending in a plan shows its method, sequence, rewards and solves."""
    from mission.planning.planner import MissionPlan

    table1 = load_scenario("table1")
    fake = fake_plans(table1, {"evolution": table1.task_ids})["evolution"]
    plan = MissionPlan(
        method="evolution",
        order=2,
        sequence=fake.sequence,
        legs=fake.legs,
        predicted_reward=450.0,
        fine_reward=449.0,
        predicted_states=[leg.arrival_state for leg in fake.legs],
        solves=54,
        iterations=9,
        wall_s=6.9,
    )
    text = repr(plan)
    assert "sequence=[1, 2, 3, 4, 5, 6, 7, 8, 9, 10]" in text and "solves=54" in text
    assert "array(" not in text and len(text) < 4000  # the samples were 17 kB of it


def test_a_replan_from_where_the_vehicle_is_stays_a_plan_of_the_scenario():
    """The supervisor's check (some tasks, from anywhere) accepts what the report's refuses."""
    from mission.planning.plan_identity import plan_mismatch
    from tests.fake_legs import FakePlanner

    table1 = load_scenario("table1")
    replan = FakePlanner(table1, []).replan(np.array([0.2, 0.3, 1.0, 0, 0, 0]), [5, 3])
    assert plan_mismatch(replan, table1, all_tasks=False) == ""
    assert "a plan from another start" in plan_mismatch(
        replan, table1, all_tasks=False, from_start=True
    )


def test_a_plan_starting_in_motion_names_the_rates():
    """Where the positions agree, the message shows what differs: v."""
    import dataclasses

    from mission.planning.plan_identity import plan_mismatch

    table1 = load_scenario("table1")
    plan = fake_plans(table1, {"evolution": table1.task_ids})["evolution"]
    first = plan.legs[0]
    v = first.v.copy()
    v[0, 0] = 0.01
    plan.legs[0] = dataclasses.replace(first, v=v)
    assert plan_mismatch(plan, table1).startswith(
        "plan: starts at v = [0.01, 0.0, 0.0], where 'table1' starts at v = [0.0, 0.0, 0.0]"
    )
