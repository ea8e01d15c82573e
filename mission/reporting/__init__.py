"""What a run tells its user: the JSON report and printed tables (`report`), files written
atomically (`files`), the figures (`plots`, `plots_spatial`), progress bars (`progress`), and
saved plans read back from a report (`saved_plan`).
"""

from mission.exports import lazy_exports

__getattr__, __dir__, __all__ = lazy_exports(
    __name__,
    {
        "make_report": "mission.reporting.report",
        "format_table": "mission.reporting.report",
        "format_history": "mission.reporting.report",
        "plot_planning": "mission.reporting.plots",
        "plot_convergence": "mission.reporting.plots",
        "write_json_atomic": "mission.reporting.files",
        "write_text_atomic": "mission.reporting.files",
        "progress_bar": "mission.reporting.progress",
        "load_plan": "mission.reporting.saved_plan",
    },
)
