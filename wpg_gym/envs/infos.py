"""The robots' infos as one dict of arrays, as Gymnasium's ``VectorEnv._add_info`` makes them, in one pass.

``_add_info`` folds one robot's info at a time into the batch, walking every key of every robot in
Python: with sixteen robots and the envs' forty-odd keys (the filter's report and the episode's totals
nested in them) it was a tenth of a vector step. :func:`batch_infos` gives the same dict (the same keys in
the same order, each with its ``_key`` mask; an array's dtype from the first robot's value: a scalar's
type, an array's dtype and shape, else objects; ``final_obs`` as objects) by gathering each key's values
over the robots at once. It takes that path where every robot's info has the same keys in the same order
(every step's, nested dicts included), and folds with ``add_info`` wherever they differ (a dict that only
some robots have, a key that appears on an episode's last step).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

__all__ = ["batch_infos"]

#: (the batch so far, one robot's info, its index) -> the batch: VectorEnv._add_info
AddInfo = Callable[[dict[str, Any], dict[str, Any], int], dict[str, Any]]


def batch_infos(infos: Sequence[dict[str, Any]], add_info: AddInfo) -> dict[str, Any]:
    """The batched infos of ``infos`` (one per robot, in order), equal to folding them with ``add_info``."""
    n = len(infos)
    if n == 0:
        return {}
    keys = tuple(infos[0])
    if any(tuple(info) != keys for info in infos[1:]):
        out: dict[str, Any] = {}
        for i, info in enumerate(infos):
            out = add_info(out, info, i)
        return out
    out = {}
    for key in keys:
        values = [info[key] for info in infos]
        v0 = values[0]
        if key == "final_obs":
            array: Any = _objects(values)
        elif isinstance(v0, dict):
            if all(isinstance(v, dict) for v in values):
                array = batch_infos(values, add_info)
            else:  # a dict for some robots only: as _add_info folds them, one after another
                sub: dict[str, Any] = {}
                for i, info in enumerate(infos):
                    sub = add_info(sub, {key: info[key]}, i)
                out[key], out[f"_{key}"] = sub[key], sub[f"_{key}"]
                continue
        else:
            t = type(v0)
            if t in (int, float, bool) or issubclass(t, np.number):
                array = np.zeros(n, dtype=t)
                if all(type(v) is t for v in values):
                    array[:] = values
                else:
                    for i, v in enumerate(values):
                        array[i] = v
            elif isinstance(v0, np.ndarray):
                array = np.zeros((n, *v0.shape), dtype=v0.dtype)
                for i, v in enumerate(values):
                    array[i] = v
            else:
                array = _objects(values)
        out[key], out[f"_{key}"] = array, np.ones(n, dtype=np.bool_)
    return out


def _objects(values: Sequence[Any]) -> np.ndarray:
    """The values in an object array, each kept as it is (as _add_info stores what it does not stack)."""
    array = np.full(len(values), fill_value=None, dtype=object)
    for i, v in enumerate(values):
        array[i] = v
    return array
