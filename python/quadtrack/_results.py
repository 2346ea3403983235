"""Helpers of the compiled module: results' fields as attributes, keyword
arguments as the YAML text the file readers parse."""

import json
import math

import numpy as np


class Record:
    """A JSON object's fields as attributes (nested objects are Records, numeric
    lists NumPy arrays with null as NaN); to_dict() gives the object back."""

    __slots__ = ("_d",)

    def __init__(self, d):
        self._d = d

    def __getattr__(self, key):
        try:
            return wrap(self._d[key])
        except KeyError:
            raise AttributeError(f"no field '{key}'") from None

    def __getitem__(self, key):
        return wrap(self._d[key])

    def __dir__(self):
        return list(self._d)

    def to_dict(self):
        return json.loads(json.dumps(self._d))

    def __repr__(self):
        return f"Record({self._d!r})"


def _numeric(x):
    return x is None or (isinstance(x, (int, float)) and not isinstance(x, bool))


def wrap(value):
    """A JSON value as an attribute: objects as Records, lists of numbers (or of
    equal-length lists of numbers) as float64 arrays, null as NaN inside them."""
    if isinstance(value, dict):
        return Record(value)
    if isinstance(value, list) and value:
        if all(_numeric(x) for x in value) and any(x is not None for x in value):
            return np.array([math.nan if x is None else x for x in value], dtype=np.float64)
        if all(isinstance(r, list) and r and all(_numeric(x) for x in r) for r in value) and (
            len({len(r) for r in value}) == 1
        ):
            return np.array([[math.nan if x is None else x for x in r] for r in value],
                            dtype=np.float64)
        return [wrap(x) for x in value]
    return value


def _plain(x):
    if isinstance(x, np.ndarray):
        return x.tolist()
    if isinstance(x, (np.floating, np.integer, np.bool_)):
        return x.item()
    if hasattr(x, "to_dict"):
        return x.to_dict()
    raise TypeError(f"cannot write {type(x).__name__} as a YAML value")


def flow_text(kwargs):
    """Keyword arguments as flow-style YAML (JSON text, which YAML reads), every
    float printed so that it reads back to the same double."""
    return json.dumps(dict(kwargs), default=_plain, allow_nan=True).replace("NaN", ".nan") \
        .replace("-Infinity", "-.inf").replace("Infinity", ".inf")
