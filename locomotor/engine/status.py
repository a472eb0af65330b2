"""Statuses of the compiled executor and the messages the Python layer shows.

Status codes live inside compiled code, messages outside (as diffrax's
``RESULTS``); a failed run is a result, never a bare exception.
"""
from __future__ import annotations

RUNNING = 0          # inside compiled code: the run goes on (a step budget returned control)
TIME = 1
SECTION = 2
TERMINAL = 3
ZENO = 4
MAX_STEPS = 5
MAX_EVENTS = 6
STEP_TOO_SMALL = 7
NONFINITE = 8
INTERRUPTED = 9      # set by the Python layer: Ctrl-C between two slices of a run
OUT_OF_MEMORY = 10   # set by the Python layer: the record buffers could not grow

# outcome name and message for each status; hints say what to try
OUTCOMES: dict[int, tuple[str, str]] = {
    TIME: ("completed", "reached the requested end time"),
    SECTION: ("completed", "reached the requested number of section crossings"),
    TERMINAL: ("fell", "a terminal event fired"),
    ZENO: ("zeno", "transitions accumulate (Zeno): each mode was left almost at once; "
                   "the model has no further motion to show"),
    MAX_STEPS: ("step_limit", "the step limit was reached; try increasing `max_steps`"),
    MAX_EVENTS: ("event_limit", "the event limit was reached; try increasing `max_events`"),
    STEP_TOO_SMALL: ("step_too_small", "the step size fell below the floating-point "
                                       "resolution of t: the flow is stiff or singular here"),
    NONFINITE: ("nonfinite", "the state became NaN or infinite"),
    INTERRUPTED: ("interrupted", "interrupted (Ctrl-C); the result holds what was computed until then"),
    OUT_OF_MEMORY: ("out_of_memory", "memory ran out for the samples and events; the result holds those "
                                     "kept until then; try `record_every` (0: none between events) or a "
                                     "smaller `record_events`"),
}
SECTION_NOT_REACHED = ("section_not_reached", "the section was never reached before the time "
                                             "limit; try a larger `t_max` or another start")
