"""TOPP-RA's smallest gridpoint count at which the independent checker finds no violation.

TOPP-RA (joint + tool limits, see ``peers.toppra_at``) enforces its constraints at the
gridpoints only, and the time-optimal answer sits exactly on the binding limit there, so between
gridpoints it exceeds it by an amount that shrinks with the grid but stays > 0 at any finite
count. The search therefore runs twice: with the limits as they are, and with every limit given
to TOPP-RA scaled by ``MARGIN`` (the safety factor a user would add). Grids go upward; the
first that passes gets repeated runs for its time, failing ones one run each (their verdict is
what matters). A grid whose predicted time (linear in the count, from the last one) would
overrun the budget is not started, and the table says so.
"""

from __future__ import annotations

import checker
import peers
from timing import stats, time_runs

GRIDS = (686, 2000, 5000, 11000, 20000, 40000, 80000)
QUICK_GRIDS = (686, 2000)
MARGIN = 0.99


def search(path, robot, v_max, a_max, scale: float, grids, budget_s: float, repeat: int,
           known: dict, cobotraj_s: float) -> dict:
    """Upward search over `grids`. `known`: {gridpoints: peer-table row} for grids the peer
    table already timed and checked with the same limits (reused, not re-run)."""
    steps, spent, first_pass, stopped = [], 0.0, None, None
    last = None  # (gridpoints, seconds per run) of the last grid run here or reused
    for n in grids:
        if n in known:
            r = known[n]
            st, duration, verdict, reused = r["time"], r["duration_s"], r["check"], True
        else:
            if last is not None:
                predicted = last[1] * n / last[0]
                if spent + predicted > budget_s:
                    stopped = (f"{n} gridpoints not run: about {predicted:.0f} s predicted, "
                               f"{budget_s - spent:.0f} s of the {budget_s:.0f} s budget left")
                    break
            e = peers.toppra_at(path, robot, v_max, a_max, n, scale)
            if isinstance(e, peers.Skip):
                return {"skipped": e.reason}
            ts, jt = time_runs(e.run, 1, 0.0, warmup=False)
            q, qd, qdd, duration = e.view(jt)
            verdict = checker.check(q, duration, robot, v_max, a_max, path, qd, qdd)
            if verdict["ok"] and repeat > 1:
                ts += time_runs(e.run, repeat - 1, budget_s, warmup=False)[0]
            st, reused = stats(ts), False
            spent += sum(ts)
        last = (n, st["median_s"])
        steps.append({"gridpoints": n, "time": st, "ratio_to_cobotraj": st["median_s"] / cobotraj_s,
                      "duration_s": duration, "limit_ratios": verdict["limit_ratios"],
                      "worst_limit": verdict["worst_limit"], "worst_ratio": verdict["worst_ratio"],
                      "ok": verdict["ok"], "reused_from_peer_table": reused})
        if verdict["ok"]:
            first_pass = steps[-1]
            break
    else:
        stopped = f"no grid up to {grids[-1]} passes"
    return {"scale": scale, "steps": steps, "first_pass": first_pass, "stopped": stopped,
            "cobotraj_s": cobotraj_s, "budget_s": budget_s}
