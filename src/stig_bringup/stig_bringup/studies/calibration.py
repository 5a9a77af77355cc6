"""The unknowns the paper leaves open, fitted to its Table 1 and Figure 1 by
likelihood (scripts/calibrate.py; the command line and report are in
calibrate.py, this module holds the stages, the run cache and the scores).

Every run is the in-process engine on the firefighting mission at one of
Table 1's rows, with the paper's U = 0.5 (the paper replaces U by 0.5 "to
obtain deterministic behaviour"; a seed then varies only the start jitter
and the patrol pattern, which is what the replicates of stage 3 vary). A
run counts its collisions at several collision distances and by several
rules at once, so the distance and the rule cost no runs of their own.

Stages:
1. timing: the Check distance, by the T term alone, at today's collision values;
2. screen: r_ref x the slot gap, one run a row, scored for every distance and rule;
3. seeds: the best cells and today's defaults, five seeds a row, whose spread
   gives the extra-Poisson dispersion of the counts.

Score of a cell (lower is better): the deviance of the paper's seven counts
under a negative binomial whose mean is the cell's rate times the paper's T,
(c + 0.5) / t * T_paper, and whose dispersion is the seeds' alpha plus the
rate's own uncertainty 1 / (c + 0.5) (the Gamma posterior of a Poisson rate
under Jeffreys' prior makes the predictive count exactly this negative
binomial); plus the T term sum ((log T / T_paper) / sigma)^2, sigma 0.1 (0.075
in Figure 1's row).
"""

import hashlib
import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from stig_bringup.engine.inprocess import run_inprocess
from stig_bringup.studies.study import FIGURE1_ROW, PAPER, TABLE1
from stig_interfaces_py.model.config import load_config, max_step
from stig_signal_world.collisions import CollisionCounter

DISTANCES = (0.3, 0.4, 0.5, 0.6, 0.8, 1.0)  # m, collision distances counted in every run
RULES = ("onsets", "onsets_less_recontacts", "pair_ticks", "per_drone")
# T's tolerance as the issue bounds it, at 2 sigma: within 20% of the paper's
# in every row, within 15% in Figure 1's row (the default mission).
SIGMA_LOG_T = 0.1
SIGMA_LOG_T_FIGURE1 = 0.075
CHECK_DISTANCES = (500.0, 550.0, 600.0, 650.0, 750.0, 1000.0)  # m, stage 1's grid
R_REFS = (0.05, 0.07, 0.1, 0.15)  # m, below the drone's size (0.25 m radius) as the paper asks
SLOT_GAPS = (1.0, 2.0)  # m, the authors' 2018 grid and this project's earlier default
SEEDS = (0, 1, 2, 3, 4)
BEST_CELLS = 1  # stage 3 runs this many of the screen's best cells, plus today's defaults
# Today's collision values (before the fit) and the stage 1 grid's key.
EARLIER = {"r_ref": 0.1, "slot_gap": 2.0, "collision_distance": 0.5, "rule": "onsets"}
MAX_SIM_TIME_S = 1500.0  # a run that stalls stops here; the paper's longest T is 551 s


@dataclass(frozen=True)
class Job:
    row: int  # Table 1 row id
    r_ref: float
    slot_gap: float
    check_distance: float
    seed: int = 0

    def config(self) -> dict:
        """Every calibrated key is set here, not left to the defaults, so a
        cached run stays valid when the defaults adopt the fitted values."""
        paper = PAPER[self.row]
        return load_config(
            "firefighting",
            {
                "speed": paper.v,
                "freq": paper.f,
                "seed": self.seed,
                "max_sim_time": MAX_SIM_TIME_S,
                "swarm": {"r_ref": self.r_ref, "u": 0.5, "stochastic": False},
                "mission": {
                    "slot_spacing_m": self.slot_gap,
                    "check_distance_m": self.check_distance,
                },
            },
        )

    def key(self) -> str:
        text = json.dumps(self.config(), sort_keys=True)
        return hashlib.sha256(text.encode()).hexdigest()[:24]


class Counters:
    """Collisions at every distance of DISTANCES, counted from the world's
    steps as the world counts its own (on_progress of run_inprocess)."""

    def __init__(self, config: dict):
        self.counters = [CollisionCounter(d, max_step(config)) for d in DISTANCES]
        self._active = None

    def __call__(self, world, status) -> None:
        # The step's start is the position before the move, and the drones it
        # counts are those flying, not lost, before it (SignalWorld.move).
        if self._active is not None and len(world.trajectory) >= 2:
            for counter in self.counters:
                counter.update(world.trajectory[-2], world.trajectory[-1], self._active)
        self._active = world.airborne & ~world.lost

    def counts(self) -> dict:
        return {
            f"{c.distance:g}": {
                "onsets": c.count,
                "recontacts": c.recontacts,
                "contact_steps": c.contact_steps,
            }
            for c in self.counters
        }


def simulate(job: Job) -> dict:
    """One run's record: T, phases, and counts at every distance."""
    config = job.config()
    counters = Counters(config)
    results = run_inprocess(config, on_progress=counters)
    return {
        "job": job.__dict__,
        "T": results["mission_duration_s"],
        "completed": results["completed"],
        "collisions": results["collisions"],
        "phases": [(p["phase"], p["start_s"]) for p in results["phases"]],
        "counts": counters.counts(),
    }


def cached_run(job: Job, cache: Path) -> dict:
    """The run from the cache, or run and kept (written whole, then renamed:
    an interrupted run leaves nothing half-written)."""
    path = cache / f"{job.key()}.json"
    if path.exists():
        return json.loads(path.read_text())
    record = simulate(job)
    cache.mkdir(parents=True, exist_ok=True)
    partial = path.with_suffix(".part")
    partial.write_text(json.dumps(record))
    partial.replace(path)
    return record


def count(record: dict, distance: float, rule: str) -> float:
    """A run's collisions by one rule: pair onsets (the project's C), onsets
    that are not re-contacts, pair-ticks in contact, or each drone counting
    its own (twice the onsets)."""
    c = record["counts"][f"{distance:g}"]
    return {
        "onsets": c["onsets"],
        "onsets_less_recontacts": c["onsets"] - c["recontacts"],
        "pair_ticks": c["contact_steps"],
        "per_drone": 2 * c["onsets"],
    }[rule]


def nb_logpmf(y, mu, alpha):
    """Log-probability of counts y under a negative binomial of mean mu and
    variance mu + alpha mu^2 (alpha > 0)."""
    from scipy.special import gammaln, xlogy

    y, mu, alpha = np.broadcast_arrays(*(np.asarray(a, dtype=np.float64) for a in (y, mu, alpha)))
    r = 1.0 / alpha
    return (
        gammaln(y + r)
        - gammaln(r)
        - gammaln(y + 1.0)
        + r * np.log(r / (r + mu))
        + xlogy(y, mu)
        - xlogy(y, r + mu)
    )


def seed_dispersion(groups: list[np.ndarray]) -> float:
    """Extra-Poisson alpha of replicate counts, by moments pooled over the
    groups (rows): sum(var - mean) / sum(mean^2), at least 0."""
    excess = sum(np.var(g, ddof=1) - np.mean(g) for g in groups if len(g) > 1)
    scale = sum(np.mean(g) ** 2 for g in groups if len(g) > 1)
    return max(0.0, float(excess / scale)) if scale > 0 else 0.0


@dataclass(frozen=True)
class Prediction:
    """What a cell predicts for one row of Table 1, from its runs there."""

    row: int
    mu: float  # expected count over the paper's T
    alpha: float
    mean_c: float  # the runs' mean count
    mean_t: float  # s

    def interval(self, level: float = 0.95) -> tuple[float, float]:
        from scipy.stats import nbinom

        r = 1.0 / self.alpha
        p = r / (r + self.mu)
        return tuple(float(v) for v in nbinom.ppf([(1 - level) / 2, (1 + level) / 2], r, p))


def predict(runs: list[dict], distance: float, rule: str, alpha_seeds: float) -> Prediction:
    row = runs[0]["job"]["row"]
    c = np.array([count(r, distance, rule) for r in runs], dtype=np.float64)
    t = np.array([r["T"] for r in runs])
    rate = (c.sum() + 0.5) / t.sum()
    return Prediction(
        row,
        rate * PAPER[row].T,
        alpha_seeds + 1.0 / (c.sum() + 0.5),
        float(c.mean()),
        float(t.mean()),
    )


def deviance(predictions: list[Prediction]) -> float:
    """2 (saturated - fitted) log-likelihood of the paper's counts."""
    y = np.array([PAPER[p.row].C for p in predictions], dtype=np.float64)
    mu = np.array([p.mu for p in predictions])
    alpha = np.array([p.alpha for p in predictions])
    return float(2.0 * np.sum(nb_logpmf(y, y, alpha) - nb_logpmf(y, mu, alpha)))


def row_timing_term(row: int, t: float) -> float:
    """((log T / T_paper) / sigma)^2 of one row, sigma tighter in Figure 1's row."""
    sigma = SIGMA_LOG_T_FIGURE1 if row == FIGURE1_ROW else SIGMA_LOG_T
    return float((np.log(t / PAPER[row].T) / sigma) ** 2)


def timing_term(predictions: list[Prediction]) -> float:
    return sum(row_timing_term(p.row, p.mean_t) for p in predictions)


@dataclass(frozen=True)
class Score:
    r_ref: float
    slot_gap: float
    distance: float
    rule: str
    deviance: float
    timing: float
    predictions: tuple[Prediction, ...]

    @property
    def total(self) -> float:
        return self.deviance + self.timing

    @property
    def cell(self) -> tuple[float, float]:
        return self.r_ref, self.slot_gap


def scores(by_cell: dict, alpha_seeds: float, rows=None) -> list[Score]:
    """Every (cell, distance, rule) scored on `rows` (all seven by default),
    best first. by_cell: (r_ref, gap) -> {row: [run records]}."""
    rows = rows or [row.id for row in TABLE1]
    out = []
    for (r_ref, gap), runs in by_cell.items():
        for distance in DISTANCES:
            for rule in RULES:
                p = tuple(predict(runs[row], distance, rule, alpha_seeds) for row in rows)
                out.append(Score(r_ref, gap, distance, rule, deviance(p), timing_term(p), p))
    return sorted(out, key=lambda s: s.total)


def fit_check_distance(timing_runs: dict) -> tuple[float, dict]:
    """Stage 1: the Check distance that minimises the T term: the grid's
    best, refined by the parabola through it and its two neighbours (T is
    not smooth in the distance over the whole grid: one parabola through all
    of it misses the minimum). timing_runs: check distance -> {row: record}.
    Returns the value rounded to 50 m, and each grid value's T term."""
    terms = {
        d: sum(row_timing_term(row, runs[row]["T"]) for row in runs)
        for d, runs in sorted(timing_runs.items())
    }
    x, y = np.array(list(terms)), np.array(list(terms.values()))
    at = int(np.clip(np.argmin(y), 1, len(x) - 2))
    around = slice(at - 1, at + 2)
    a, b, _ = np.polyfit(x[around], y[around], 2)
    best = -b / (2 * a) if a > 0 else x[np.argmin(y)]
    # To 50 m: 5 s of Check at 10 m/s, a tenth of the T term's sigma at row 2.
    best = np.clip(best, x[around].min(), x[around].max())
    return float(50.0 * np.round(best / 50.0)), terms


def exponential_b(predictions: list[Prediction]) -> float:
    """b of C/T = a exp(-b f/v), the paper's form, fitted (Poisson, log T
    offset) to a cell's predicted counts over the paper's T."""
    from stig_bringup.studies.study import fit_form

    rows = [PAPER[p.row] for p in predictions]
    return fit_form(
        [r.f / r.v for r in rows], [p.mu for p in predictions], [r.T for r in rows], "exponential"
    ).b
