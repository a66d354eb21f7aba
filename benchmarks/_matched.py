"""The matched-accuracy verdict the upwind comparisons share (bench_multi_section,
bench_axial_waves): how many cells the upwind scheme needs to be as accurate as the model,
and how much more that costs than the model's hour."""

from __future__ import annotations


def print_matched_cost(cells, rows, target: float, model_hour_s: float, target_x: float,
                       what: str = "error", text=lambda err: f"{err:.2e}") -> None:
    """``rows[i]`` = (error, cost of an hour [s]) of the upwind run with ``cells[i]`` cells;
    ``target``: the model's error; the model is at least (cost of the most accurate run
    still worse than it) / ``model_hour_s`` times faster, and met if that is ``target_x``."""
    worse = [(n, err, cost) for n, (err, cost) in zip(cells, rows) if err > target]
    better = [(n, err, cost) for n, (err, cost) in zip(cells, rows) if err <= target]
    if not worse:
        print(f"  matched accuracy: every upwind run is as accurate; the cheapest, "
              f"{cells[0]} cells, costs {rows[0][1] / model_hour_s:.1f}x multi_section")
        return
    n, err, cost = worse[-1]
    bound = cost / model_hour_s
    found = f"more than {n} cells (still {text(err)} off there, at {bound:.0f}x the model's cost)"
    if better:
        found += f", at most {better[0][0]} cells ({better[0][2] / model_hour_s:.0f}x)"
    print(f"  matched accuracy ({what} {target:.2e}): the upwind scheme needs {found}; "
          f"multi_section is at least {bound:.0f}x faster; target >= {target_x:g}x: "
          f"{'met' if bound >= target_x else 'MISSED'}")
