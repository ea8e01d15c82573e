"""Where the work runs: executors for batches of independent legs and layouts (`executor`: in
this process, a local process pool, Dask) and campaigns of the methods on many random layouts
(`campaign`), their results read as distributions, a table and box plots (`campaign_summary`).
"""

from mission.exports import lazy_exports

__getattr__, __dir__, __all__ = lazy_exports(
    __name__,
    {
        "make_executor": "mission.execution.executor",
        "SerialExecutor": "mission.execution.executor",
        "PoolExecutor": "mission.execution.executor",
        "DaskExecutor": "mission.execution.executor",
        "CampaignSpec": "mission.execution.campaign",
        "run_campaign": "mission.execution.campaign",
        "format_summary": "mission.execution.campaign_summary",
        "plot_campaign": "mission.execution.campaign_summary",
    },
)
