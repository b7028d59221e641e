"""Does a reduction's lead over the raw readings grow with the sonars?

For each arena and reduction (family and dim: Isomap to 2 dims) with jobs at two or more
sonar counts, each beside the IBP over the same sonars' raw readings (``IBP.<S>``), a row per
sonar count:

- ``lead``: the reduction's mean final fitness minus IBP.S's, with its percentile
  bootstrap 95 % interval (``lead_low``/``lead_high``; each condition's runs resampled on
  their own, scipy's ``bootstrap``);
- ``change``: the lead at S minus the lead at the fewest sonars (``change_from``), with its
  percentile bootstrap interval (the four conditions' runs resampled on their own) and a
  two-sided bootstrap p-value (``p_change``: twice the share of resampled changes on the
  far side of 0), Holm's adjustment over the file's rows (``p_change_holm``; ``python -m
  embedrl.report`` adjusts them again with ``against.csv``'s tests, one family a page).

The rank tests of each lead (Mann-Whitney, Holm) are ``against.csv``'s, of ``python -m
embedrl.report FOLDER --against raw``, which writes this table as ``lead.csv``.
"""

from __future__ import annotations

import numpy as np
from scipy import stats as scipy_stats

from embedrl.names import MethodId
from embedrl.report import stats, tables
from embedrl.report.findings import against
from embedrl.report.summary import finals_of
from embedrl.runs import Job

COLUMNS = ["arena", "reduction", "sensors", "left", "right", "left_runs", "right_runs",
           "left_mean", "right_mean", "lead", "lead_low", "lead_high", "change_from", "change",
           "change_low", "change_high", "p_change", "p_change_holm"]
FORMATS = {"p_change": ".4g", "p_change_holm": ".4g"}
RESAMPLES = 10_000


def _gap(a, b, axis=-1):
    return np.mean(a, axis=axis) - np.mean(b, axis=axis)


def _change(a, b, c, d, axis=-1):
    return _gap(a, b, axis) - _gap(c, d, axis)


def _boot(samples, statistic, seed: int):
    """The percentile 95 % interval and the resampled values of ``statistic``."""
    if all(np.ptp(s) == 0 for s in samples):       # every resample is these runs
        value = float(statistic(*samples))
        return value, value, np.array([value])
    res = scipy_stats.bootstrap(samples, statistic, n_resamples=RESAMPLES, vectorized=True,
                                paired=False, method="percentile", random_state=seed)
    return (float(res.confidence_interval.low), float(res.confidence_interval.high),
            res.bootstrap_distribution)


def lead_rows(jobs: list[Job], seed: int = 0) -> list[dict]:
    """The table's rows (see the module's docstring), by arena, reduction and sonars."""
    done = {(j.arena, j.label): j for j in jobs if j.metrics}
    groups: dict = {}
    for c in against(jobs, "raw"):            # each reduction beside IBP over its sonars
        job, raw = done[(c.arena, c.left[0])], done[(c.arena, c.right[0])]
        # +align: apart; the collection's sonars (+of360) are the sonar count's
        variant = "+".join(v for v in MethodId.parse(job.label).variants
                           if not v.startswith("of"))
        key = (c.arena, f"{job.family}, {job.dim} dims", variant)
        groups.setdefault(key, []).append((job.sensors, job, raw))
    rows = []
    for (arena, reduction, _), members in sorted(groups.items()):
        if len(members) < 2:
            continue
        members.sort(key=lambda m: m[0])
        base = None
        for sensors, job, raw in members:
            left, right = finals_of(job), finals_of(raw)
            low, high, _ = _boot((left, right), _gap, seed)
            row = {"arena": arena, "reduction": reduction, "sensors": sensors,
                   "left": job.label, "right": raw.label, "left_runs": left.size,
                   "right_runs": right.size, "left_mean": float(left.mean()),
                   "right_mean": float(right.mean()), "lead": float(_gap(left, right)),
                   "lead_low": low, "lead_high": high}
            if base is None:
                base = (sensors, left, right)
            else:
                samples = (left, right, base[1], base[2])
                low, high, spread = _boot(samples, _change, seed)
                p = min(1.0, 2 * min(np.mean(spread <= 0), np.mean(spread >= 0)))
                row.update(change_from=base[0], change=float(_change(*samples)),
                           change_low=low, change_high=high, p_change=float(p))
            rows.append(row)
    stats.holm_columns(rows, {"p_change": "p_change_holm"})
    return rows


def to_csv(rows: list[dict]) -> str:
    return tables.write_csv(rows, COLUMNS, FORMATS)
