""""Did you mean ...": the nearest names to a mistyped one, for error messages."""
from __future__ import annotations

import difflib
from typing import Iterable


def did_you_mean(name, choices: Iterable[str]) -> str:
    """``"; did you mean 'k'?"`` when ``name`` is close to one of ``choices``
    (difflib's ratio of 0.6 or more, as click uses for commands; case
    ignored), else ``""``: a tail for an error message."""
    choices = [str(c) for c in choices]
    if not isinstance(name, str) or not choices:
        return ""
    lowered = {c.lower(): c for c in choices}
    close = difflib.get_close_matches(name.lower(), list(lowered), n=3, cutoff=0.6)
    if not close:
        return ""
    return "; did you mean " + " or ".join(repr(lowered[c]) for c in close) + "?"
