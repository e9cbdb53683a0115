"""The disturbance-recovery envelope of ``coaxsim sweep`` from Python: the same settings, the
same defaults, the same cells solved by the same code, so the result is the CLI's
``envelope.csv`` bit for bit."""

from . import _core


def columns(csv_text):
    """An ``envelope.csv`` text as ``{column: list}`` (numbers as float, text as str)."""
    lines = csv_text.strip().splitlines()
    names = lines[0].split(",")
    cols = {n: [] for n in names}
    for line in lines[1:]:
        # The last column (recovery windows) may hold commas inside quotes.
        parts = line.split(",", len(names) - 1)
        for n, v in zip(names, parts):
            try:
                cols[n].append(float(v))
            except ValueError:
                cols[n].append(v)
    return cols


def sweep(kinds=None, durations=None, signs="both", gains=None, vary=None, altitude=7.0, horizon=30.0,
          tol=0.01, model="planar", params=None, threads=0, shard=None):
    """Solves the envelope with ``coaxsim sweep``'s flags as keywords (``kinds`` a list such as
    ``["force-x", "torque"]``, ``durations`` s, ``gains`` controller definitions, ``vary``
    ``"KEY=V1,V2"``, ``shard`` ``"I/N"``; ``params`` None means the thesis's sweep settings).
    Returns ``{"csv": text of envelope.csv, "columns": {name: list}}``."""
    text = _core.sweep_csv(kinds=kinds, durations=durations, signs=signs, gains=gains, vary=vary,
                           altitude=altitude, horizon=horizon, tol=tol, model=model, params=params,
                           threads=threads, shard=shard)
    return {"csv": text, "columns": columns(text)}


def merge(texts):
    """Shards' ``envelope.csv`` texts joined as ``coaxsim sweep merge`` joins them."""
    text = _core.merge_csv(list(texts))
    return {"csv": text, "columns": columns(text)}
