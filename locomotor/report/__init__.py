"""Report pages: one self-contained HTML file per model, reproduction,
sweep store, continuation, basin or viability kernel (``locomotor report``,
``reproduce --html``, ``report-sweep``, ``continue --html``, ``basin --html``,
``viability --html``).  The file needs no network to be
viewed: styles, scripts and figures are inline (see docs/design.md).
"""
from .analysis_pages import continuation_report, sweep_report
from .model_page import ModelReport, model_report
from .page import write_page
from .reproduce_page import comparison_table, reproduce_report
from .robustness_pages import basin_report, viability_report

__all__ = ["ModelReport", "model_report", "reproduce_report", "comparison_table", "sweep_report",
           "continuation_report", "basin_report", "viability_report", "write_page"]
