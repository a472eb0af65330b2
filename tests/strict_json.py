"""JSON as the command line promises it: exactly one value, with no NaN or
Infinity (Python's json module accepts both unless told not to)."""
import json


def strict_json(text: str):
    """``text`` parsed as one JSON value; a NaN or Infinity token raises ValueError."""
    def refuse(token):
        raise ValueError(f"non-strict JSON constant {token}")

    return json.loads(text, parse_constant=refuse)
