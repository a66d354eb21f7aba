"""Least-squares fit of named case keys, with confidence intervals and identifiability.

Generic over the residuals (:mod:`drill_twin.calibration.surface` gives the drill-string
ones): ``residuals(case) -> {group name: residual array}``, all in one unit. The fit is
:func:`scipy.optimize.least_squares` (trust-region reflective, 2-point Jacobian with a
relative step of ``diff_step``, the keys' schema ranges as bounds) over the keys scaled by
their starting values. Each group is weighted by 1 / (RMS sqrt(correlation time)) at a
first optimum (so it counts by the independent values it holds) and, when there are
several groups, refitted with those weights.

Confidence intervals come from the weighted Jacobian J and residuals r at the optimum
(:func:`covariance`): ``(J^T J)^-1``, or, when the residuals come in clusters (the replay
segments), the cluster-robust sandwich; the 95 % half-width is Student's t (0.975) times
the standard deviation. They are local: they describe the cost's curvature at the optimum.
Noise in the recorded speed that drives the replay (errors in variables) and the shallow
valley along which C_eb, mu_cb and gamma_b trade off can move an estimate further than its
interval (docs/observer.md gives the errors measured in the tests).

A key is *not determined* by the data, and gets no number, when its Jacobian column is zero
(changing it does not change the data), when the columns are (numerically) dependent so that
the key's interval is unbounded, or when its 95 % interval is wider than its value or than
its allowed range. The determined keys are then refitted with the others held at their
starting values.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, replace

import numpy as np

from drill_twin.case.schema import keys_by_name

RANK_TOLERANCE = 1e-8     # relative singular value below which J is rank deficient
MAX_ITERATIONS = 25      # per pass: a stick-slip cost is never smooth to the last digit


@dataclass(frozen=True)
class KeyFit:
    """One key: its start, its estimate (None if not determined), the 95 % half-width."""

    name: str
    unit: str
    start: float
    value: float | None
    half_width_95: float | None
    reason: str = ""

    @property
    def determined(self) -> bool:
        return self.value is not None


@dataclass(frozen=True)
class FitResult:
    case: object
    keys: tuple
    rms: dict
    rms_start: dict
    n_residuals: int
    condition: float
    correlations: dict
    evaluations: int
    elapsed_s: float
    message: str

    @property
    def determined(self) -> tuple:
        return tuple(k for k in self.keys if k.determined)


def check_keys(names) -> list[str]:
    """The names as a list of fit-able (float) case keys; ValueError naming a bad one."""
    from difflib import get_close_matches

    out = []
    for name in names:
        key = keys_by_name().get(name)
        if key is None:
            close = get_close_matches(name, keys_by_name(), n=1)
            hint = f" (did you mean '{close[0]}'?)" if close else ""
            raise ValueError(f"unknown case key '{name}'{hint}")
        if key.kind is not float:
            raise ValueError(f"case key '{name}' is not a number and cannot be fitted")
        if key.array:
            raise ValueError(f"case key '{name}' is an array (one value per section or survey "
                             f"station) and cannot be fitted: identify fits single numbers")
        if name in out:
            raise ValueError(f"case key '{name}' is given twice")
        out.append(name)
    if not out:
        raise ValueError("name at least one case key to fit")
    return out


def _bounds(name, scale):
    key = keys_by_name()[name]
    lo = -np.inf if key.minimum is None else key.minimum
    if key.exclusive_min:
        lo = lo + 1e-12 * max(abs(scale), 1.0)
    hi = np.inf if key.maximum is None else key.maximum
    return lo / scale, hi / scale


class _Problem:
    def __init__(self, case, names, residuals, weights, progress=None):
        self.case, self.names, self.residuals, self.weights = case, names, residuals, weights
        self.scale = np.array([abs(getattr(case, n)) or 1.0 for n in names])
        self.evaluations, self.progress = 0, progress

    def case_at(self, x):
        # trial points skip validation (a trial may briefly have mu_cb > mu_sb; the physics
        # is fine with it); the final case is validated by with_changes
        return replace(self.case, **{n: float(v) for n, v in zip(self.names, x * self.scale)})

    def groups(self, x):
        self.evaluations += 1
        groups = self.residuals(self.case_at(x))
        if self.progress is not None:
            self.progress(self.evaluations, _rms(groups))
        return groups

    def __call__(self, x):
        g = self.groups(x)
        return np.concatenate([g[k] * self.weights.get(k, 1.0) for k in g])


def correlation_time(r: np.ndarray) -> float:
    """Integrated autocorrelation time of a residual series, in samples (1 for white noise):
    1 + 2 sum of its autocorrelations over the initial positive run of lags (Geyer 1992).
    The residuals then hold about m / this many independent values."""
    r = np.asarray(r, dtype=float) - np.mean(r)
    n = r.size
    if n < 4 or not np.any(r):
        return 1.0
    size = 1 << int(np.ceil(np.log2(2 * n)))
    f = np.fft.rfft(r, size)
    acf = np.fft.irfft(f * np.conj(f), size)[:n]
    acf /= acf[0]
    pairs = acf[1:n - 1:2] + acf[2:n:2] if n > 2 else np.zeros(0)   # Geyer's pair sums
    stop = np.flatnonzero(pairs <= 0)
    k = 2 * int(stop[0]) if stop.size else n - 1
    return float(max(1.0, 1.0 + 2.0 * acf[1:k + 1].sum()))


def _rms(groups):
    return {k: float(np.sqrt(np.mean(v ** 2))) for k, v in groups.items()}


def _solve(problem, x0, diff_step, iterations=MAX_ITERATIONS):
    from scipy.optimize import least_squares

    lo, hi = zip(*(_bounds(n, s) for n, s in zip(problem.names, problem.scale)))
    x0 = np.clip(x0, np.array(lo) + 1e-12, np.array(hi) - 1e-12)
    return least_squares(problem, x0, bounds=(lo, hi), method="trf", diff_step=diff_step,
                         x_scale=1.0, ftol=1e-4, xtol=1e-5,
                         max_nfev=iterations)


def _group_weights(groups) -> dict:
    """1 / (RMS sqrt(correlation time)) per group: each group then counts by the number of
    independent values it holds, and the weighted residuals have unit variance per one."""
    return {k: 1.0 / (max(float(np.sqrt(np.mean(v ** 2))), 1e-300)
                      * np.sqrt(correlation_time(v))) for k, v in groups.items()}


def covariance(jac, fun, clusters=None):
    """Covariance of the estimates from the weighted Jacobian and residuals at the optimum.

    Without ``clusters``: ``(J^T J)^-1`` (the weights already hold s^2 and the correlation
    time). With ``clusters`` (a label per residual: the replay segments, the drive windows):
    the cluster-robust sandwich ``B (sum_c g_c g_c^T) B``, ``B = (J^T J)^-1``,
    ``g_c = J_c^T r_c``, scaled by G/(G - 1): noise in the state a segment starts from
    moves all of that segment's residuals together, which the plain formula misses.
    Returns (covariance, degrees of freedom for Student's t)."""
    m, n = jac.shape
    bread = np.linalg.inv(jac.T @ jac)
    if clusters is None:
        return bread, max(m - n, 1)
    labels, inverse = np.unique(clusters, return_inverse=True)
    g = np.zeros((labels.size, n))
    np.add.at(g, inverse, jac * fun[:, None])
    groups = labels.size
    meat = g.T @ g * groups / max(groups - 1, 1)
    return bread @ meat @ bread, max(groups - 1, 1)


def _verdicts(problem, jac, fun, clusters, explain):
    from scipy.stats import t as student_t

    m, n = jac.shape
    norms = np.sqrt((jac ** 2).sum(axis=0))
    ok = norms > 1e-12 * max(norms.max(), 1e-300)
    sv = np.linalg.svd(jac[:, ok] / norms[ok], compute_uv=False) if ok.any() else np.zeros(1)
    cond = float(sv[0] / sv[-1]) if sv[-1] > 0 else math.inf
    cov, dof = np.full((n, n), np.nan), max(m - n, 1)
    if ok.any() and sv[-1] > RANK_TOLERANCE * sv[0]:
        idx = np.flatnonzero(ok)
        sub, dof = covariance(jac[:, ok], fun, clusters)
        cov[np.ix_(idx, idx)] = sub
    q = float(student_t.ppf(0.975, dof))
    out = []
    for i, name in enumerate(problem.names):
        key, scale = keys_by_name()[name], problem.scale[i]
        value, start = float(problem.x[i] * scale), float(getattr(problem.case, name))
        hw = q * math.sqrt(cov[i, i]) * scale if np.isfinite(cov[i, i]) else math.inf
        span = (key.maximum - key.minimum) if key.maximum is not None else math.inf
        if not ok[i]:
            reason = "changing it does not change the surface data"
        elif not math.isfinite(hw):
            reason = (f"the data determine it only together with other keys (Jacobian "
                      f"condition number {cond:.3g})")
        elif hw >= abs(value) or 2 * hw >= span:
            reason = f"its 95 % interval (+-{hw:.3g}) is wider than the value itself"
        else:
            out.append(KeyFit(name, key.unit, start, value, hw))
            continue
        hint = explain(name)
        out.append(KeyFit(name, key.unit, start, None, None,
                          reason + (f"; {hint}" if hint else "")))
    corr = {}
    for i in range(n):
        for j in range(i + 1, n):
            c = cov[i, j] / math.sqrt(cov[i, i] * cov[j, j])
            if np.isfinite(c) and abs(c) > 0.9:
                corr[(problem.names[i], problem.names[j])] = float(c)
    return out, cond, corr


def _fit_free(case, free, residuals, first, diff_step, groups_at_start, progress, iterations):
    """One fit of the keys ``free``: (problem, x, weighted Jacobian and residuals at x,
    message)."""
    problem = _Problem(case, free, residuals, {}, progress)
    x = np.array([getattr(first or case, n) for n in free]) / problem.scale
    sol = _solve(problem, x, diff_step, iterations)
    problem.weights = _group_weights(problem.groups(sol.x))
    if len(groups_at_start) > 1:
        sol = _solve(problem, sol.x, diff_step, iterations)
        jac, fun = np.asarray(sol.jac), sol.fun
    else:
        weight = problem.weights[next(iter(groups_at_start))]
        jac, fun = np.asarray(sol.jac) * weight, sol.fun * weight
    problem.x = sol.x
    return problem, sol.x, jac, fun, sol.message


def _probe(case, names, residuals, start_groups, explain, diff_step):
    """Keys whose change leaves every residual exactly as it was are not fitted at all:
    (keys to fit, {key: KeyFit saying so}, evaluations used)."""
    free, lost = [], {}
    base = np.concatenate(list(start_groups.values()))
    for name in names:
        value = getattr(case, name)
        trial = replace(case, **{name: value + diff_step * max(abs(value), 1.0)})
        moved = np.concatenate(list(residuals(trial).values()))
        if moved.shape == base.shape and np.array_equal(moved, base):
            key = keys_by_name()[name]
            hint = explain(name)
            lost[name] = KeyFit(name, key.unit, float(value), None, None,
                                "changing it does not change the surface data"
                                + (f"; {hint}" if hint else ""))
        else:
            free.append(name)
    return free, lost, 1 + len(names)


def fit_case_keys(case, names, residuals, explain=lambda name: "", diff_step=1e-2,
                  progress=None, first=None, iterations=MAX_ITERATIONS) -> FitResult:
    """Fit ``names`` of ``case`` to ``residuals`` (see the module doc).

    ``first``: a case holding better starting values of the keys than ``case`` (say from
    :func:`~drill_twin.calibration.initial.friction_start`); the keys' ``start`` in the
    result stay those of ``case``, and a key the data do not determine keeps its value in
    ``case``. ``progress(evaluations, rms_by_group)`` is called after each evaluation;
    ``iterations`` bounds each least-squares pass (a polish from a close start needs few)."""
    t0 = time.perf_counter()
    names = check_keys(names)
    start_groups = residuals(case)
    rms_start = _rms(start_groups)
    free, fixed_reasons, evaluations = _probe(case, names, residuals, start_groups, explain,
                                              diff_step)
    verdicts, cond, corr, message = [], math.nan, {}, "no key changes the surface data"
    while free:
        problem, x, jac, fun, message = _fit_free(case, free, residuals, first, diff_step,
                                                  start_groups, progress, iterations)
        evaluations += problem.evaluations
        clusters = residuals.clusters() if hasattr(residuals, "clusters") else None
        verdicts, cond, corr = _verdicts(problem, jac, fun, clusters, explain)
        lost = [v for v in verdicts if not v.determined]
        if not lost or len(lost) == len(verdicts):
            break
        for v in lost:
            fixed_reasons[v.name] = v
        free = [v.name for v in verdicts if v.determined]
    fitted = {v.name: v.value for v in verdicts if v.determined}
    final = case.with_changes(**fitted) if fitted else case
    by_name = {v.name: v for v in verdicts} | fixed_reasons
    keys = tuple(by_name[n] for n in names)
    final_groups = residuals(final)
    return FitResult(final, keys, _rms(final_groups), rms_start,
                     sum(v.size for v in final_groups.values()), cond, corr, evaluations + 1,
                     time.perf_counter() - t0, message)


def merge_fits(case, names, fits) -> FitResult:
    """One result from fits of disjoint key sets of ``case`` (keys in the order of
    ``names``)."""
    by_name = {k.name: k for f in fits for k in f.keys}
    fitted = {k.name: k.value for k in by_name.values() if k.determined}
    rms, rms_start, corr = {}, {}, {}
    for f in fits:
        rms.update(f.rms)
        rms_start.update(f.rms_start)
        corr.update(f.correlations)
    return FitResult(case.with_changes(**fitted) if fitted else case,
                     tuple(by_name[n] for n in names), rms, rms_start,
                     sum(f.n_residuals for f in fits),
                     max((f.condition for f in fits), default=math.nan), corr,
                     sum(f.evaluations for f in fits), sum(f.elapsed_s for f in fits),
                     "; ".join(f.message for f in fits))
