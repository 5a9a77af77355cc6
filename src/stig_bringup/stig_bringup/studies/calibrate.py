"""python scripts/calibrate.py: the collision unknowns and the Check
distance fitted to the paper's Table 1 and Figure 1 (stages and scores in
calibration.py). Resumable: every finished run is kept in the cache folder,
keyed by its full scenario; a repeat costs nothing."""

import argparse
import csv
import multiprocessing
import sys
import time
from pathlib import Path

import numpy as np

from stig_bringup.studies import calibration as cal
from stig_bringup.studies.study import FIGURE1_ROW, PAPER, TABLE1, figure1_rows, figure1_text

ROWS = [row.id for row in TABLE1]
# Reproduced needs the deviance's chi-square p above this; the parameters
# fitted are r_ref, the slot gap and the collision distance.
P_REPRODUCED = 0.05
FITTED_PARAMETERS = 3
PAPER_B, B_TOLERANCE = 3.26, 0.5  # the paper's exp fit: C/T = 826 exp(-3.26 f/v)


def parse_args(argv):
    parser = argparse.ArgumentParser(
        prog="calibrate.py",
        description="Fit the collision unknowns (r_ref, slot gap, collision distance, "
        "counting rule) and the Check distance to the paper's Table 1 and Figure 1.",
    )
    parser.add_argument("--output", type=Path, default=Path("docs/calibration"))
    parser.add_argument(
        "--cache", type=Path, default=Path("runs/calibration"), help="finished runs, kept"
    )
    parser.add_argument("--workers", type=int, default=2, help="runs at a time (default 2)")
    args = parser.parse_args(argv)
    if args.workers < 1:
        parser.error(f"--workers must be at least 1, got {args.workers}")
    for name in ("output", "cache"):
        path = getattr(args, name)
        if path.exists() and not path.is_dir():
            parser.error(f"--{name} {path} exists and is not a folder")
    return args


def _run_job(job_and_cache):
    job, cache = job_and_cache
    return cal.cached_run(job, cache)


def run_jobs(jobs: list, args, stage: str) -> dict:
    """Runs (or reads from the cache) every job, `workers` at a time, with a
    progress bar; returns job -> record."""
    from tqdm import tqdm

    records = {}
    with multiprocessing.get_context("fork").Pool(args.workers) as pool:
        results = pool.imap(_run_job, [(job, args.cache) for job in jobs])
        for job, record in tqdm(zip(jobs, results), total=len(jobs), desc=stage, unit="run"):
            records[job] = record
    return records


def by_row(records: dict, jobs) -> dict:
    out = {}
    for job in jobs:
        out.setdefault(job.row, []).append(records[job])
    return out


def main(argv=None) -> int:
    args = parse_args(argv)
    started = time.perf_counter()
    earlier = cal.EARLIER
    timing_jobs = {
        d: [cal.Job(row, earlier["r_ref"], earlier["slot_gap"], d) for row in ROWS]
        for d in cal.CHECK_DISTANCES
    }
    timing = run_jobs([j for jobs in timing_jobs.values() for j in jobs], args, "1 timing")
    check_distance, timing_terms = cal.fit_check_distance(
        {d: {j.row: timing[j] for j in jobs} for d, jobs in timing_jobs.items()}
    )

    cells = [(r, g) for r in cal.R_REFS for g in cal.SLOT_GAPS]
    screen_jobs = {c: [cal.Job(row, *c, check_distance) for row in ROWS] for c in cells}
    screen = run_jobs([j for jobs in screen_jobs.values() for j in jobs], args, "2 screen")
    screen_scores = cal.scores({c: by_row(screen, jobs) for c, jobs in screen_jobs.items()}, 0.0)

    best_cells = []
    for score in screen_scores:
        if score.cell not in best_cells:
            best_cells.append(score.cell)
    chosen_cells = best_cells[: cal.BEST_CELLS]
    if (earlier["r_ref"], earlier["slot_gap"]) not in chosen_cells:
        chosen_cells.append((earlier["r_ref"], earlier["slot_gap"]))
    seed_jobs = {
        c: [cal.Job(row, *c, check_distance, seed) for row in ROWS for seed in cal.SEEDS]
        for c in chosen_cells
    }
    seeds = run_jobs([j for jobs in seed_jobs.values() for j in jobs], args, "3 seeds")
    seed_runs = {c: by_row(seeds, jobs) for c, jobs in seed_jobs.items()}

    report = Report(
        check_distance,
        timing_terms,
        timing_jobs,
        timing,
        screen_scores,
        seed_runs,
        [*timing.values(), *screen.values(), *seeds.values()],
    )
    args.output.mkdir(parents=True, exist_ok=True)
    report.write(args.output, time.perf_counter() - started)
    print(report.outcome_line())
    print(f"wrote {args.output}/calibration.md")
    return 0


class Report:
    def __init__(
        self, check_distance, timing_terms, timing_jobs, timing, screen, seed_runs, records
    ):
        self.records = records  # every run of the three stages
        self.check_distance = check_distance
        self.timing_terms = timing_terms
        self.timing_jobs, self.timing = timing_jobs, timing
        self.screen = screen
        self.seed_runs = seed_runs
        # The dispersion between seeds, for the distance and rule the screen chose.
        top = screen[0]
        self.alpha = cal.seed_dispersion(
            [
                np.array([cal.count(r, top.distance, top.rule) for r in runs])
                for cell in seed_runs.values()
                for runs in cell.values()
            ]
        )
        self.scores = cal.scores(seed_runs, self.alpha)
        self.best = self.scores[0]
        self.by_collisions = min(self.scores, key=lambda s: s.deviance)

    # ---- the verdict
    def _p_value(self, score) -> float:
        from scipy.stats import chi2

        return float(chi2.sf(score.deviance, len(ROWS) - FITTED_PARAMETERS))

    def _zero_seeds_row1(self, score) -> int:
        runs = self.seed_runs[score.cell][1]
        return sum(cal.count(r, score.distance, score.rule) == 0 for r in runs)

    def criteria(self, score) -> dict:
        p7 = next(p for p in score.predictions if p.row == 7)
        t_ratios = [p.mean_t / PAPER[p.row].T for p in score.predictions]
        b = cal.exponential_b(list(score.predictions))
        return {
            f"deviance chi-square p > {P_REPRODUCED}": (
                self._p_value(score) > P_REPRODUCED,
                f"p = {self._p_value(score):.3g}",
            ),
            "row 1 zero in at least 4 of 5 seeds": (
                self._zero_seeds_row1(score) >= 4,
                f"{self._zero_seeds_row1(score)} of {len(cal.SEEDS)}",
            ),
            "row 7 at most 5": (p7.mu <= 5, f"{p7.mu:.1f} over the paper's T"),
            f"exp fit's b within {PAPER_B} +/- {B_TOLERANCE}": (
                abs(b - PAPER_B) <= B_TOLERANCE,
                f"b = {b:.2f}",
            ),
            "T within 20% in every row": (
                all(0.8 <= r <= 1.2 for r in t_ratios),
                f"T / paper {min(t_ratios):.2f}-{max(t_ratios):.2f}",
            ),
        }

    def outcome(self) -> str:
        met = self.criteria(self.best)
        if all(ok for ok, _ in met.values()):
            return "reproduced"
        b_ok = met[f"exp fit's b within {PAPER_B} +/- {B_TOLERANCE}"][0]
        ratio = self._constant_factor(self.best)
        if b_ok and ratio is not None and 1.5 <= ratio:
            return "defined differently"
        return "structural"

    def _constant_factor(self, score) -> float | None:
        """The paper's counts over the cell's, pooled over rows 2-6 (where
        both count many), or None without counts."""
        ours = sum(p.mu for p in score.predictions if p.row in (2, 3, 4, 5, 6))
        theirs = sum(PAPER[r].C for r in (2, 3, 4, 5, 6))
        return theirs / ours if ours > 0 else None

    def outcome_line(self) -> str:
        b = self.best
        return (
            f"outcome: {self.outcome()}; chosen r_ref {b.r_ref:g} m, slot gap {b.slot_gap:g} m, "
            f"collision distance {b.distance:g} m, rule {b.rule}, check distance "
            f"{self.check_distance:g} m (deviance {b.deviance:.1f}, T term {b.timing:.1f})"
        )

    # ---- leave one out
    def leave_one_out(self) -> list[tuple]:
        """Each row predicted by the cell, distance and rule best on the other six."""
        out = []
        for row in ROWS:
            others = [r for r in ROWS if r != row]
            best = cal.scores(self.seed_runs, self.alpha, others)[0]
            runs = self.seed_runs[best.cell][row]
            p = cal.predict(runs, best.distance, best.rule, self.alpha)
            low, high = p.interval()
            out.append((row, best, p, low, high, low <= PAPER[row].C <= high))
        return out

    # ---- writing
    def write(self, folder: Path, wall_s: float) -> None:
        self._write_runs_csv(folder / "runs.csv")
        self._write_scores_csv(folder / "cells.csv")
        self._plot_surface(folder / "surface.png")
        self._plot_timeline(folder / "timeline.png")
        (folder / "calibration.md").write_text(self.markdown(wall_s))

    def _write_runs_csv(self, path: Path) -> None:
        with path.open("w", newline="") as f:
            out = csv.writer(f)
            out.writerow(
                ["row", "v", "f", "r_ref", "slot_gap", "check_distance", "seed", "T", "completed"]
                + [f"onsets_{d:g}" for d in cal.DISTANCES]
                + [f"recontacts_{d:g}" for d in cal.DISTANCES]
                + [f"contact_steps_{d:g}" for d in cal.DISTANCES]
            )
            seen = set()
            for r in self.records:
                job = r["job"]
                key = tuple(job.values())
                if key in seen:
                    continue
                seen.add(key)
                counts = r["counts"]
                out.writerow(
                    [job["row"], PAPER[job["row"]].v, PAPER[job["row"]].f, job["r_ref"]]
                    + [job["slot_gap"], job["check_distance"], job["seed"], r["T"]]
                    + [r["completed"]]
                    + [
                        counts[f"{d:g}"][k]
                        for k in ("onsets", "recontacts", "contact_steps")
                        for d in cal.DISTANCES
                    ]
                )

    def _write_scores_csv(self, path: Path) -> None:
        with path.open("w", newline="") as f:
            out = csv.writer(f)
            out.writerow(
                ["stage", "r_ref", "slot_gap", "distance", "rule", "deviance", "T_term", "total"]
                + [f"mu_row{r}" for r in ROWS]
            )
            for stage, scores in (("screen", self.screen), ("seeds", self.scores)):
                for s in scores:
                    out.writerow(
                        [stage, s.r_ref, s.slot_gap, s.distance, s.rule]
                        + [f"{s.deviance:.3f}", f"{s.timing:.3f}", f"{s.total:.3f}"]
                        + [f"{p.mu:.2f}" for p in s.predictions]
                    )

    def _plot_surface(self, path: Path) -> None:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        rule = self.best.rule
        gaps = sorted({s.slot_gap for s in self.screen})
        r_refs = sorted({s.r_ref for s in self.screen})
        fig, axes = plt.subplots(1, len(gaps), figsize=(5 * len(gaps), 4), squeeze=False)
        for ax, gap in zip(axes[0], gaps):
            grid = np.full((len(r_refs), len(cal.DISTANCES)), np.nan)
            for s in self.screen:
                if s.slot_gap == gap and s.rule == rule:
                    grid[r_refs.index(s.r_ref), cal.DISTANCES.index(s.distance)] = s.total
            image = ax.imshow(np.log10(grid), origin="lower", aspect="auto", cmap="viridis_r")
            ax.set_xticks(range(len(cal.DISTANCES)), [f"{d:g}" for d in cal.DISTANCES])
            ax.set_yticks(range(len(r_refs)), [f"{r:g}" for r in r_refs])
            ax.set_xlabel("collision distance (m)")
            ax.set_ylabel("r_ref (m)")
            ax.set_title(f"slot gap {gap:g} m, rule {rule}")
            fig.colorbar(image, ax=ax, label="log10 (deviance + T term)")
        fig.suptitle("Screen (one run a row, U = 0.5): lower is closer to the paper's Table 1")
        fig.tight_layout()
        fig.savefig(path, dpi=110)
        plt.close(fig)

    def _row2_run(self, score):
        return self.seed_runs[score.cell][FIGURE1_ROW][0]

    def _plot_timeline(self, path: Path) -> None:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        run = self._row2_run(self.best)
        colours = {
            "initialisation": "#bbbbbb",
            "firefighting": "#d62728",
            "check": "#ff7f0e",
            "landing": "#1f77b4",
            "landed": "#2ca02c",
        }
        fig, ax = plt.subplots(figsize=(9, 2.2))
        phases = run["phases"] + [("end", run["T"])]
        for (name, start), (_, end) in zip(phases[:-1], phases[1:]):
            ax.barh(0, end - start, left=start, color=colours[name], label=name)
        for snap in figure1_rows(run["phases"]):
            ax.axvline(snap.time_s, color="k", lw=1)
            ax.text(
                snap.time_s,
                0.5,
                f"{snap.time_s:g} s\n{snap.paper.name.lower()}",
                ha="center",
                va="bottom",
                fontsize=7,
            )
        handles, labels = ax.get_legend_handles_labels()
        unique = dict(zip(labels, handles))
        ax.legend(unique.values(), unique.keys(), loc="lower right", fontsize=7, ncol=5)
        ax.set_yticks([])
        ax.set_ylim(-0.6, 1.2)
        ax.set_xlabel("time (s)")
        ax.set_title(
            f"Row 2 (v 10 m/s, f 30 Hz), fitted defaults: phases; lines: Figure 1's "
            f"snapshots (T = {run['T']:.0f} s; paper 264 s)",
            fontsize=9,
        )
        fig.tight_layout()
        fig.savefig(path, dpi=110)
        plt.close(fig)

    def markdown(self, wall_s: float) -> str:
        """The report: one section a stage, the chosen values, out of sample."""
        lines = [
            "# Calibration: the unknowns fitted to the paper's Table 1 and Figure 1",
            "",
            "Made by `python scripts/calibrate.py` (stig_bringup/studies/calibration.py: "
            "stages, likelihood). Every run: in-process engine, 100 drones, the paper's U = 0.5.",
            f"This report's own run took {wall_s / 60:.0f} min; a run already in the cache "
            "costs nothing.",
            "",
            f"**{self.outcome_line()}.**",
            "",
            *self._timing_section(),
            *self._screen_section(),
            *self._seeds_section(),
            *self._chosen_section(),
            *self._out_of_sample_section(),
        ]
        return "\n".join(lines) + "\n"

    def _timing_section(self) -> list[str]:
        lines = [
            "## Stage 1: the Check distance, from T alone",
            "",
            f"T term sum((log T/T_paper)/sigma)^2 over the 7 rows (sigma {cal.SIGMA_LOG_T}, "
            f"{cal.SIGMA_LOG_T_FIGURE1} in row {FIGURE1_ROW}) at today's "
            f"collision values: "
            + ", ".join(f"{d:g} m: {t:.1f}" for d, t in self.timing_terms.items())
            + f"; the minimum (the parabola through the grid's best and its neighbours): "
            f"**{self.check_distance:g} m**.",
            "",
            "| check distance | " + " | ".join(f"row {r}" for r in ROWS) + " |",
            "|---|" + "---|" * len(ROWS),
        ]
        for d, jobs in self.timing_jobs.items():
            lines.append(
                f"| {d:g} m | "
                + " | ".join(
                    f"T {self.timing[j]['T']:.0f} ({self.timing[j]['T'] / PAPER[j.row].T:.2f})"
                    for j in jobs
                )
                + " |"
            )
        return lines

    def _screen_section(self) -> list[str]:
        lines = [
            "",
            "## Stage 2: screen (one run a row), best 12 of "
            f"{len(self.screen)} (cell x distance x rule)",
            "",
            *self._score_header(),
        ]
        lines += [self._score_row(s) for s in self.screen[:12]]
        return lines + [
            "",
            "Likelihood surface (the chosen rule): surface.png.",
            "",
            "![surface](surface.png)",
            "",
        ]

    def _seeds_section(self) -> list[str]:
        lines = [
            f"## Stage 3: {len(cal.SEEDS)} seeds a row for the screen's best "
            f"{'cell' if cal.BEST_CELLS == 1 else f'{cal.BEST_CELLS} cells'} and today's values",
            "",
            f"Extra-Poisson dispersion between seeds (moments, pooled over rows): "
            f"alpha = {self.alpha:.3f}.",
            "",
            *self._score_header(),
        ]
        lines += [self._score_row(s) for s in self.scores[:10]]
        earlier = next(
            s
            for s in self.scores
            if (s.r_ref, s.slot_gap, s.distance, s.rule)
            == (
                cal.EARLIER["r_ref"],
                cal.EARLIER["slot_gap"],
                cal.EARLIER["collision_distance"],
                cal.EARLIER["rule"],
            )
        )
        return lines + [self._score_row(earlier, "today's values: "), ""]

    def _chosen_section(self) -> list[str]:
        b = self.best
        lines = [
            "## The chosen values against the paper, with 95% predictive intervals",
            "",
            "| row | v | f | paper C | predicted C [95%] | paper T | our T |",
            "|---|---|---|---|---|---|---|",
        ]
        for p in b.predictions:
            low, high = p.interval()
            lines.append(
                f"| {p.row} | {PAPER[p.row].v:g} | {PAPER[p.row].f:g} | {PAPER[p.row].C} | "
                f"{p.mu:.1f} [{low:.0f}, {high:.0f}] | {PAPER[p.row].T:g} | {p.mean_t:.1f} |"
            )
        lines += ["", "Criteria of 'reproduced':", ""]
        for name, (ok, figure) in self.criteria(b).items():
            lines.append(f"- {'met' if ok else 'not met'}: {name} ({figure})")
        factor = self._constant_factor(b)
        lines += [
            "",
            f"The paper's counts over ours, rows 2-6 pooled: {factor:.2f}." if factor else "",
            "",
        ]
        return lines

    def _out_of_sample_section(self) -> list[str]:
        b, c = self.best, self.by_collisions
        lines = [
            "## Out of sample",
            "",
            "Each row predicted by the cell, distance and rule best on the other six, "
            "among stage 3's cells:",
            "",
            "| row | chosen on the others | predicted [95%] | paper | inside |",
            "|---|---|---|---|---|",
        ]
        for row, s, p, low, high, inside in self.leave_one_out():
            lines.append(
                f"| {row} | r_ref {s.r_ref:g}, gap {s.slot_gap:g}, d {s.distance:g}, {s.rule} | "
                f"{p.mu:.1f} [{low:.0f}, {high:.0f}] | {PAPER[row].C} | "
                f"{'yes' if inside else 'no'} |"
            )
        return lines + [
            "",
            f"Figure 1 from the collision fit alone (deviance only, no T term: r_ref "
            f"{c.r_ref:g}, gap {c.slot_gap:g}, d {c.distance:g}, {c.rule}), row 2 seed 0:",
            "",
            "```",
            figure1_text(self._row2_run(c)["phases"]),
            "```",
            "",
            "The chosen values' row 2 against Figure 1:",
            "",
            "```",
            figure1_text(self._row2_run(b)["phases"]),
            "```",
            "",
            "![timeline](timeline.png)",
            "",
            "Files: runs.csv (every run: its counts at every distance), cells.csv (every "
            "score), surface.png, timeline.png.",
        ]

    @staticmethod
    def _score_header() -> list[str]:
        return [
            "| r_ref | slot gap | distance | rule | deviance | T term | "
            + " | ".join(f"row {r}" for r in ROWS)
            + " |",
            "|---|---|---|---|---|---|" + "---|" * len(ROWS),
            "| paper | | | | | | " + " | ".join(str(PAPER[r].C) for r in ROWS) + " |",
        ]

    @staticmethod
    def _score_row(s, prefix: str = "") -> str:
        return (
            f"| {prefix}{s.r_ref:g} | {s.slot_gap:g} | {s.distance:g} | {s.rule} | "
            f"{s.deviance:.1f} | {s.timing:.1f} | "
            + " | ".join(f"{p.mu:.0f}" for p in s.predictions)
            + " |"
        )


if __name__ == "__main__":
    sys.exit(main())
