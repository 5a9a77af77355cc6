"""Pictures of a run, for the output folder."""

from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # headless: files only
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from stig_bringup.scene import MODE_RGB, mission_outlines, temperature_scale  # noqa: E402
from stig_interfaces_py.layout import initial_layout  # noqa: E402


def plot_trajectories(config: dict, trajectory: np.ndarray, results: dict, path: Path) -> None:
    """Top view: every drone's path (T, N, D), its start and its goal; lost
    drones in red. In 3D also a side view (x, z) beside it."""
    _, goal = initial_layout(config)
    size = config["domain_size"]
    views = [(0, 1)] if trajectory.shape[2] == 2 else [(0, 1), (0, 2)]
    fig, axes = plt.subplots(1, len(views), figsize=(7 * len(views), 7), dpi=110, squeeze=False)
    colours = plt.cm.hsv(np.linspace(0, 1, trajectory.shape[1], endpoint=False))
    width = 0.6 if trajectory.shape[1] <= 200 else 0.25
    lost = results["lost_drones"]
    # The side view draws flight only: a drone on the ground (z = 0) is not in the air.
    flying = np.where(trajectory[..., -1:] > 0.0, trajectory, np.nan)
    for ax, (a, b) in zip(axes[0], views):
        drawn = trajectory if b == 1 else flying
        for i in range(trajectory.shape[1]):
            ax.plot(drawn[:, i, a], drawn[:, i, b], lw=width, color=colours[i], alpha=0.8)
        start = trajectory[0]
        ax.scatter(
            start[:, a],
            start[:, b],
            s=8,
            facecolors="none",
            edgecolors="k",
            linewidths=0.5,
            label="start",
        )
        ax.scatter(goal[:, a], goal[:, b], s=6, marker="x", c="k", linewidths=0.5, label="goal")
        if lost:
            end = trajectory[-1, lost]
            ax.scatter(end[:, a], end[:, b], s=20, c="red", label=f"lost ({len(lost)})")
        if b == 1:
            ax.set(xlim=(0, size), ylim=(0, size), aspect="equal", ylabel="y [m]")
        else:  # up to the highest flight: a mission's band is a few metres of a 100 m domain
            top = min(size, 1.25 * float(trajectory[..., 2].max()))
            ax.set(xlim=(0, size), ylim=(0, top), ylabel="z [m] (side view, in flight)")
        ax.set_xlabel("x [m]")
        ax.legend(loc="upper right", fontsize=8)
    fig.suptitle(
        f"{results['scenario']}{' in 3D' if len(views) == 2 else ''}: {results['drones']} "
        f"drones, v = {results['speed']:g} m/s, f = {results['freq']:g} Hz\nC = "
        f"{results['collisions']}, T = {results['mission_duration_s']:.1f} s"
        f"{', interrupted' if results['interrupted'] else ''}",
        fontsize=10,
    )
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


SITUATIONS = {
    "initial": "a) initial condition",
    "water": "b) water collection (cyan)",
    "recharging": "c) recharging (red)",
    "check": "d) fire extinction, check",
    "landing": "e) hovering (green) & landing (magenta)",
    "landed": "f) landed (black) on docking station",
}


def plot_mission(config: dict, snapshots: dict, results: dict, path: Path) -> None:
    """Top views at the first occurrence of the mission's main situations
    (paper Figure 1): temperature field, drones coloured by mode, the
    recharging area (red circle), the water source (blue circle), the
    waiting area (green) and the landing arena (dashed, around the docking
    slots and the waiting area)."""
    size = config["domain_size"]
    outlines = mission_outlines(config)
    low_k, high_k = temperature_scale(config)
    fig, axes = plt.subplots(2, 3, figsize=(15, 10.4), dpi=100, constrained_layout=True)
    image = None
    for ax, (name, title) in zip(axes.flat, SITUATIONS.items()):
        ax.set(xlim=(0, size), ylim=(0, size), aspect="equal", xlabel="x [m]", ylabel="y [m]")
        shot = snapshots.get(name)
        if shot is None:
            ax.set_title(f"{title}: not reached", fontsize=10)
            continue
        # Row 0 of the fire grid is the southern edge, hence origin="lower".
        image = ax.imshow(
            shot["temperature"],
            origin="lower",
            extent=(0, size, 0, size),
            cmap="jet",
            vmin=low_k,
            vmax=high_k,
        )
        for name, (outline, colour) in outlines.items():
            arena = name == "landing arena"
            ax.plot(*outline.T, color=colour, lw=1.0 if arena else 1.5, ls="--" if arena else "-")
        ax.scatter(*shot["position"].T, s=9, c=MODE_RGB[shot["mode"]], edgecolors="none")
        ax.set_title(f"{title}, t = {shot['time_s']:.0f} s", fontsize=10)
    if image is not None:
        fig.colorbar(image, ax=axes, label="temperature [K]", shrink=0.8)
    fire = {True: "fire out", False: "fire NOT out", None: "the fire's state unknown"}[
        results.get("fire_extinguished")
    ]  # unknown when the fire's process reported nothing
    fig.suptitle(
        f"firefighting: {config['drones']} drones, "
        f"v = {config['speed']:g} m/s, f = {config['freq']:g} Hz: C = {results['collisions']}, "
        f"T = {results['mission_duration_s']:.1f} s, {fire}"
    )
    fig.savefig(path)
    plt.close(fig)


def plot_rates(rows, stats: list[dict], attractors: list[str], path: Path) -> None:
    """C/T against f/v on a log axis: for each attractor the U = 0.5 runs,
    the seeds' means with their 95% intervals and the fitted curve; and the
    paper's rows and curve. A rate of 0, whose log is -infinity, is drawn as
    a down triangle on the axis floor."""
    from stig_bringup.study import TABLE1, fit_paper, fit_rows

    series = []  # (label, x, y, low, high, colour, marker)
    colours = {"pso": "tab:blue", "spread": "tab:orange"}
    for attractor in attractors:
        colour = colours.get(attractor, "tab:purple")
        fixed = [
            r for r in rows if r.attractor == attractor and not r.stochastic and r.C is not None
        ]
        series.append(
            (
                f"{attractor}, U = 0.5",
                [r.f_over_v for r in fixed],
                [r.c_over_t for r in fixed],
                None,
                None,
                colour,
                "o",
            )
        )
        seeded = [s for s in stats if s["attractor"] == attractor and s["seeds"]]
        if seeded:
            series.append(
                (
                    f"{attractor}, random U: mean, 95%",
                    [s["f_over_v"] * 1.02 for s in seeded],
                    [s["C_over_T_mean"] for s in seeded],
                    [s["C_over_T_low"] for s in seeded],
                    [s["C_over_T_high"] for s in seeded],
                    colour,
                    "s",
                )
            )
    series.append(
        (
            "paper",
            [r.f / r.v for r in TABLE1],
            [r.C / r.T for r in TABLE1],
            None,
            None,
            "tab:green",
            "D",
        )
    )
    positive = np.array([y for s in series for y in s[2] if y > 0])
    floor = 0.3 * positive.min() if len(positive) else 1e-3
    xs = np.concatenate([np.asarray(s[1], dtype=np.float64) for s in series])
    grid = np.linspace(0.9 * xs.min(), 1.05 * xs.max(), 200)
    fig, ax = plt.subplots(figsize=(7.5, 5.0), dpi=110)
    for label, x, y, low, high, colour, marker in series:
        x, y = np.asarray(x, dtype=np.float64), np.asarray(y, dtype=np.float64)
        hit = y > 0
        if low is not None:
            low, high = np.asarray(low, dtype=np.float64), np.asarray(high, dtype=np.float64)
            ax.errorbar(
                x[hit],
                y[hit],
                yerr=[y[hit] - np.maximum(low[hit], 0.5 * floor), high[hit] - y[hit]],
                fmt=marker,
                c=colour,
                mfc="white",
                capsize=3,
                label=label,
                zorder=3,
            )
        else:
            ax.scatter(x[hit], y[hit], c=colour, marker=marker, label=label, zorder=3)
        if np.any(~hit):
            ax.scatter(
                x[~hit], np.full(np.count_nonzero(~hit), floor), c=colour, marker="v", zorder=3
            )
    for attractor in attractors:
        fit = fit_rows([r for r in rows if r.attractor == attractor])
        if fit is not None:
            ax.plot(
                grid,
                fit(grid),
                c=colours.get(attractor, "tab:purple"),
                lw=1,
                label=f"{attractor} fit: {fit.formula()}",
            )
    paper = fit_paper()
    ax.plot(grid, paper(grid), c="tab:green", lw=1, label=f"paper fit: {paper.formula()}")
    ax.set_yscale("log")
    ax.set_ylim(bottom=0.7 * floor)
    ax.set(
        xlabel="f / v [1/m]",
        ylabel="C / T [1/s]",
        title="Collision rate against samples per metre flown (triangles on the floor: C = 0)",
    )
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def plot_grid(speeds, freqs, c_over_t: np.ndarray, collisions: np.ndarray, path: Path) -> None:
    """Heat map of C/T (len(speeds), len(freqs)) on a log colour scale, each
    cell labelled with C/T and C (a cell without collisions is grey); dashed
    lines of constant f/v, along which the paper expects equal C/T."""
    from matplotlib.colors import LogNorm

    positive = c_over_t[c_over_t > 0]
    norm = LogNorm(vmin=positive.min(), vmax=positive.max()) if len(positive) else None
    fig, ax = plt.subplots(figsize=(7.5, 5.5), dpi=110)
    cmap = plt.cm.viridis.copy()
    cmap.set_bad("lightgrey")
    image = ax.imshow(
        np.ma.masked_less_equal(c_over_t, 0.0),
        origin="lower",
        aspect="auto",
        cmap=cmap,
        norm=norm,
        extent=(-0.5, len(freqs) - 0.5, -0.5, len(speeds) - 0.5),
    )
    for a in range(len(speeds)):
        for b in range(len(freqs)):
            text = (
                "failed"
                if np.isnan(c_over_t[a, b])
                else f"{c_over_t[a, b]:.3f}\nC = {collisions[a, b]:g}"
            )
            ax.text(
                b,
                a,
                text,
                ha="center",
                va="center",
                fontsize=7,
                color="black" if c_over_t[a, b] <= 0 or np.isnan(c_over_t[a, b]) else "white",
            )
    # f/v = k is a straight line through the grid's (index) coordinates only where both axes are
    # evenly spaced.
    f_of = np.interp(np.linspace(0, len(freqs) - 1, 100), np.arange(len(freqs)), freqs)
    for k in (1.0, 2.0, 4.0):
        v_line = f_of / k
        ax.plot(
            np.linspace(0, len(freqs) - 1, 100),
            np.interp(v_line, speeds, np.arange(len(speeds)), left=np.nan, right=np.nan),
            "w--",
            lw=0.8,
        )
        ax.text(
            len(freqs) - 0.55,
            np.interp(freqs[-1] / k, speeds, np.arange(len(speeds)), right=np.nan),
            f"f/v = {k:g}",
            color="white",
            fontsize=7,
            ha="right",
            va="bottom",
        )
    ax.set_xticks(range(len(freqs)), [f"{f:g}" for f in freqs])
    ax.set_yticks(range(len(speeds)), [f"{v:g}" for v in speeds])
    ax.set(
        xlabel="f [Hz]",
        ylabel="v [m/s]",
        title="Collision rate C/T [1/s] over speed and frequency",
    )
    if norm is not None:
        fig.colorbar(image, ax=ax, label="C / T [1/s]")
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def plot_scaling(rows, path: Path) -> None:
    """Ticks per second, startup and peak memory per process against N, for
    each engine: rows of (N, engine, results)."""
    fig, axes = plt.subplots(1, 3, figsize=(13, 4), dpi=110)
    for engine, style in (("inprocess", "o-"), ("ros", "s-")):
        mine = sorted((n, r) for n, e, r in rows if e == engine)
        if not mine:
            continue
        n = [k for k, _ in mine]
        label = "in process" if engine == "inprocess" else "ROS graph"
        axes[0].plot(n, [r["ticks"] / r["wall_time_s"] for _, r in mine], style, label=label)
        axes[1].plot(n, [r["startup_s"] for _, r in mine], style, label=label)
        kinds = mine[0][1]["peak_rss_mb"].keys()
        for kind in kinds:
            peak = [r["peak_rss_mb"][kind] for _, r in mine]
            axes[2].plot(
                n,
                [max(p) if isinstance(p, list) else p for p in peak],
                style,
                label=f"{label}: {'a host' if kind == 'hosts' else kind}",
            )
    axes[0].axhline(30.0, color="grey", lw=0.8, ls="--", label="real time at 30 Hz")
    for ax, title, unit in zip(
        axes,
        ("ticks per second", "startup (launch to first tick)", "peak memory per process"),
        ("ticks/s", "s", "MiB"),
        strict=True,
    ):
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("drones N")
        ax.set_ylabel(unit)
        ax.set_title(title)
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7)
    fig.suptitle("Scaled crossing (side-by-side crossings of 100 drones), f = 30 Hz, v = 10 m/s")
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
