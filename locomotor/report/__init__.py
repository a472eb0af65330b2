"""Report pages: one self-contained HTML file per model, reproduction,
sweep store or continuation (``locomotor report``, ``reproduce --html``,
``report-sweep``, ``continue --html``).  The file needs no network to be
viewed: styles, scripts and figures are inline (see docs/design.md).
"""
from .model_page import SECTIONS, ModelReport, model_report
from .page import write_page

__all__ = ["ModelReport", "SECTIONS", "model_report", "write_page"]
