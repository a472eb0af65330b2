"""Report pages: one self-contained HTML file per model, reproduction,
sweep store or continuation (``locomotor report``, ``reproduce --html``,
``report-sweep``, ``continue --html``).  The file needs no network to be
viewed: styles, scripts and figures are inline (see docs/design.md).
"""
from .analysis_pages import continuation_report, sweep_report
from .model_page import ModelReport, model_report
from .page import write_page
from .reproduce_page import comparison_table, reproduce_report

__all__ = ["ModelReport", "model_report", "reproduce_report", "comparison_table", "sweep_report",
           "continuation_report", "write_page"]
