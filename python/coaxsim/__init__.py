"""coaxsim in Python: the thrust-vector coaxial UAV of A. W. North's MSc thesis *Modeling,
Control, and Hardware Development of a Thrust-Vector Coaxial UAV*, stepped in Rust.

- :class:`Vehicle`: one vehicle, ``step(u)`` with u = [thrust N, gimbal roll rad, gimbal pitch
  rad, yaw torque N·m], ``state`` (NED/FRD, SI units), disturbances, ``linearize()``;
- :class:`Fleet`: n vehicles stepped in one call from a (n, 4) array, in parallel;
- :class:`Feedback`: the thesis's state-feedback controller as a callable, and its inner loop;
- :func:`replay`: a scenario file (or dict) replayed as ``coaxsim replay`` does;
- :func:`sweep`: the disturbance-recovery envelope of ``coaxsim sweep``;
- :func:`fit_thrust`, :func:`fit_tf`: the fits of ``coaxsim fit``;
- ``coaxsim.gym``: Gymnasium environments (``CoaxSim/Hover-v0``, ``CoaxSim/Recover-v0``);
- ``coaxsim.ray``: the sweep and rollouts on a Ray cluster (``pip install "coaxsim[ray]"``).
"""

import json as _json
import os as _os

from . import _core
from ._core import STATE_FIELDS as _FIELDS
from ._core import VERSION as __version__
from ._core import Feedback, Fleet, Vehicle, fit_tf

__all__ = ["Vehicle", "Fleet", "Feedback", "replay", "sweep", "fit_thrust", "fit_tf",
           "STATE_FIELDS", "state_slice"]

#: The state vector's fields and widths, in order: what ``Vehicle.state_vector()`` and each
#: row of ``Fleet.states()`` hold.
STATE_FIELDS = [(name, width) for name, width in _FIELDS]


def state_slice(name):
    """The slice of the state vector that holds field ``name`` (e.g. ``"position_ned"``)."""
    at = 0
    for field, width in STATE_FIELDS:
        if field == name:
            return slice(at, at + width)
        at += width
    raise KeyError(f"no state field {name!r}; the fields are {[f for f, _ in STATE_FIELDS]}")


def replay(scenario, params=None, gains=None):
    """Replays a scenario, or a recorded flight, as ``coaxsim replay`` does.

    ``scenario`` is a path to a scenario file, or a dict with the file's keys (as
    ``tomllib.load`` would give), or a flight recorded with ``coaxsim run --record
    FLIGHT.tlog`` (a path ending in ``.tlog``, its replay journal beside it). Returns
    ``{"columns": {name: numpy array}, "summary": dict}``: the columns of the CLI's
    ``telemetry.csv`` with the same numbers bit for bit (``mode`` a list of str) and its
    ``summary.json`` without the wall-clock fields.

    For a flight, ``summary["identical"]`` says whether the replay sent exactly the recorded
    frames. ``params`` (a path to another parameter file, or a dict of parameters changed by
    name on the recorded vehicle, e.g. ``{"VEH_MASS": 1.26}``) and ``gains`` (``"computed"``,
    ``"thesis-printed"``, ``"thesis-matlab"``) fly the same inputs on a changed vehicle or
    controller: ``columns`` are then that flight's, ``recorded`` the recorded flight's, and
    ``summary["changed"]`` holds its figures of merit and their differences.
    """
    path = _os.fspath(scenario) if isinstance(scenario, (str, _os.PathLike)) else None
    if path is not None and path.endswith(".tlog"):
        if isinstance(params, dict):
            return _core.replay_flight(path, set=[(k, float(v)) for k, v in params.items()],
                                       gains=gains)
        params_path = None if params is None else _os.fspath(params)
        return _core.replay_flight(path, params_path=params_path, gains=gains)
    if params is not None or gains is not None:
        raise TypeError("replay: params and gains change a recorded flight (a .tlog); a "
                        "scenario sets them in its file")
    if isinstance(scenario, dict):
        return _core.replay(toml_text=_to_toml(scenario))
    if isinstance(scenario, (str, _os.PathLike)):
        return _core.replay(path=_os.fspath(scenario))
    raise TypeError("replay: expected a path to a scenario file or a dict")


def fit_thrust(rpm, thrust, torque=None, params=None, linear=False):
    """Fits thrust (N) against rotor speed (rpm) as ``coaxsim fit thrust``; see its docs."""
    import numpy as np
    as_array = lambda a: None if a is None else np.ascontiguousarray(a, dtype=np.float64)
    return _core.fit_thrust(as_array(rpm), as_array(thrust), as_array(torque), params, linear)


def sweep(*args, **kwargs):
    """The disturbance-recovery envelope of ``coaxsim sweep`` (see :mod:`coaxsim.envelope`)."""
    from .envelope import sweep as run
    return run(*args, **kwargs)


def _toml_value(v):
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float)):
        return repr(float(v)) if isinstance(v, float) else str(v)
    if isinstance(v, str):
        return _json.dumps(v)
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{_json.dumps(str(k))} = {_toml_value(x)}" for k, x in v.items()) + "}"
    raise TypeError(f"scenario value {v!r}: expected bool, number, str, list or dict")


def _to_toml(d):
    """A scenario dict as TOML text: plain keys first, then tables, then arrays of tables."""
    lines, tables, arrays = [], [], []
    for k, v in d.items():
        if isinstance(v, dict):
            tables.append((k, v))
        elif isinstance(v, list) and v and all(isinstance(x, dict) for x in v):
            arrays.append((k, v))
        else:
            lines.append(f"{_json.dumps(str(k))} = {_toml_value(v)}")
    for k, v in tables:
        lines.append(f"[{_json.dumps(str(k))}]")
        lines += [f"{_json.dumps(str(a))} = {_toml_value(b)}" for a, b in v.items()]
    for k, items in arrays:
        for item in items:
            lines.append(f"[[{_json.dumps(str(k))}]]")
            lines += [f"{_json.dumps(str(a))} = {_toml_value(b)}" for a, b in item.items()]
    return "\n".join(lines) + "\n"
