"""Matplotlib figures of the paper, drawn headless (Agg) into PNG files."""

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.ticker import FuncFormatter, MaxNLocator

# The paper's colour code for methods and for the hill car's actions.
METHOD_STYLE = {"diva": ("DIVA (model-based)", "tab:red"),
                "diva-mf": ("DIVA (model-free)", "tab:orange"),
                "diva-iter": ("DIVA + rank policy iteration (≤ 3)", "tab:purple"),
                "sarsa": ("SARSA(λ), tile coding, 100 episodes", "tab:blue")}
ACTION_COLOURS = {"backward": "tab:blue", "neutral": "tab:green", "forward": "tab:red"}


def friction_sweep(stats: dict, path, time_limit: int = 1000,
                   significant: dict | None = None) -> Path:
    """Fig. 2: steps to the goal (median, with the band from the 25th to the 75th
    percentile of the runs; a failed run counts as the time limit) against friction, one
    line per method, the number of runs per point written beside it, and a star where a
    DIVA method differs from SARSA(λ) at p < 0.05 (two-sided Mann-Whitney U).

    `stats`: ``{method: {"friction", "median", "q25", "q75", "runs": [...]}}``;
    `significant`: ``{method: [frictions]}`` to star.
    """
    fig, ax = plt.subplots(figsize=(7.2, 4.6), dpi=120)
    extra_colours = iter(["tab:cyan", "tab:brown", "tab:olive", "tab:pink"])
    significant = significant or {}
    most = max(n for series in stats.values() for n in series["runs"])
    for method, series in stats.items():
        f, median, q25, q75 = (np.asarray(series[k], dtype=float)
                               for k in ("friction", "median", "q25", "q75"))
        if method in METHOD_STYLE:
            label, colour = METHOD_STYLE[method]
            ax.plot(f, median, marker="o", ms=4, color=colour, label=label)
            ax.fill_between(f, q25, q75, color=colour, alpha=0.15)
            _mark_runs(ax, f, median, series["runs"], most, colour)
            stars = [k for k, x in enumerate(f) if x in significant.get(method, ())]
            ax.plot(f[stars], median[stars], ls="none", marker="*", ms=11, color=colour,
                    markeredgecolor="black", markeredgewidth=0.5)
        else:  # e.g. SARSA with another training budget: a dashed line, no band
            label = method.replace("sarsa-", "SARSA(λ), ") + " episodes"
            runs = set(series["runs"])
            if len(runs) == 1 and most not in runs:  # the whole series has fewer runs
                label += f" ({runs.pop()} runs per point)"
            colour = next(extra_colours, "grey")
            ax.plot(f, median, marker="s", ms=4, ls="--", color=colour, label=label)
            if len(set(series["runs"])) > 1:
                _mark_runs(ax, f, median, series["runs"], most, colour)
    if "sarsa" in stats:  # the star's key only where SARSA(λ) ran to compare with
        ax.plot([], [], ls="none", marker="*", ms=11, color="white", markeredgecolor="black",
                label="differs from SARSA(λ), p < 0.05")
    ax.axhline(time_limit, color="grey", linestyle=":", linewidth=1)
    ax.text(0.99, time_limit, "time limit (failure) ", va="bottom", ha="right", fontsize=8,
            color="grey", transform=ax.get_yaxis_transform())
    ax.set_ylim(0, time_limit * 1.08)
    # At most 6 ticks, printed short (0.005, not 0.0050): a narrow range's 9 default
    # ticks of 6 characters ran into each other.
    ax.xaxis.set_major_locator(MaxNLocator(nbins=6, steps=[1, 2, 2.5, 5, 10]))
    ax.xaxis.set_major_formatter(FuncFormatter(lambda value, _: f"{value:g}"))
    ax.set_xlabel("friction (fraction of speed lost per control step)")
    ax.set_ylabel("control steps to the goal (0.03 s each)")
    ax.set_title(f"Hill car: median steps to the goal\nband: 25th-75th percentile; {most} "
                 f"run{'s' if most != 1 else ''} per point unless marked", fontsize=9)
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=7, frameon=False)
    fig.tight_layout()
    return _save(fig, path)


def _mark_runs(ax, x, y, runs, most: int, colour) -> None:
    # "n=..." beside each point with fewer runs than the figure's usual number.
    for xi, yi, n in zip(x, y, runs, strict=True):
        if n != most:
            ax.annotate(f"n={n}", (xi, yi), textcoords="offset points", xytext=(3, 4),
                        fontsize=6, color=colour)


def _save(fig, path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path)
    plt.close(fig)
    return path


def _action_image(actions: np.ndarray, names) -> np.ndarray:
    from matplotlib.colors import to_rgb

    palette = np.array([to_rgb(ACTION_COLOURS.get(n, "grey")) for n in names])
    return palette[actions]


def hill_car_panels(panels: dict, extent, names, path) -> Path:
    """Fig. 1 (a-f) for the hill car, from fields on a (speed, position) grid.

    `panels` may hold: ``mss`` (list of (T, 2) sequences), ``utility`` (rows, cols),
    ``sarsa_value``, ``diva_actions``, ``sarsa_actions``, ``q_actions`` (action indices).
    `extent` = (x_min, x_max, v_min, v_max); row 0 of every field is the highest speed.
    """
    order = [("mss", "(a) Murphy state sequence"), ("utility", "(b) DIVA utility U"),
             ("sarsa_value", "(c) SARSA(λ) value max_a q"),
             ("diva_actions", "(d) DIVA policy argmax_a U(tr(s, a))"),
             ("sarsa_actions", "(e) SARSA(λ) policy"),
             ("q_actions", "(f) model-free DIVA: argmax_a Q_U(s, a)")]
    fig, axes = plt.subplots(2, 3, figsize=(13, 7.5), dpi=110)
    for ax, (key, title) in zip(axes.flat, order, strict=True):
        ax.set_title(title, fontsize=10)
        ax.set_xlabel("position x (m)")
        ax.set_ylabel("speed dx/dt (m/s)")
        if key not in panels:
            ax.text(0.5, 0.5, "not run", ha="center", transform=ax.transAxes)
            continue
        data = panels[key]
        if key == "mss":
            for sequence in data:
                points = ax.scatter(sequence[:, 0], sequence[:, 1],
                                    c=np.arange(len(sequence)), s=3, cmap="viridis")
            fig.colorbar(points, ax=ax, label="time step in the MSS")
            ax.set_xlim(extent[0], extent[1])
            ax.set_ylim(extent[2], extent[3])
        elif key.endswith("actions"):
            ax.imshow(_action_image(data, names), extent=extent, aspect="auto")
            from matplotlib.patches import Patch

            ax.legend(handles=[Patch(color=ACTION_COLOURS[n], label=n) for n in names
                               if n in ACTION_COLOURS], fontsize=7, loc="upper center",
                      bbox_to_anchor=(0.5, -0.16), ncol=3, frameon=False)
        else:
            image = ax.imshow(data, extent=extent, aspect="auto", cmap="viridis")
            label = {"utility": "utility U (higher = better)",
                     "sarsa_value": "max_a q(s, a) (minus steps to go)"}.get(key, key)
            fig.colorbar(image, ax=ax, label=label)
    fig.tight_layout()
    return _save(fig, path)


def bicycle_data(rows: list[dict], path) -> Path:
    """Runs balanced (fraction) against the number of MSS, one line per MSS length.

    `rows`: dicts with ``mss``, ``length``, ``balanced_fraction``.
    """
    fig, ax = plt.subplots(figsize=(5.6, 4.0), dpi=120)
    for length in sorted({r["length"] for r in rows}):
        points = sorted((r["mss"], r["balanced_fraction"]) for r in rows if r["length"] == length)
        ax.plot(*zip(*points, strict=True), marker="o", label=f"MSS of {length} states")
    ax.set_xscale("log")
    ax.set_xlabel("number of Murphy sequences")
    ax.set_ylabel("runs balanced 30,000 steps (fraction)")
    ax.set_ylim(-0.05, 1.05)
    ax.set_title("Bicycle (Randløv's model): data needed")
    ax.legend()
    fig.tight_layout()
    return _save(fig, path)


def bicycle_trajectory(states: np.ndarray, dt: float, path, title: str = "") -> Path:
    """Tilt and handlebar angle over time of one balance episode."""
    fig, ax = plt.subplots(figsize=(7.0, 3.4), dpi=120)
    t = np.arange(len(states)) * dt
    ax.plot(t, np.degrees(states[:, 1]), label="tilt ω", lw=0.8)
    ax.plot(t, np.degrees(states[:, 0]), label="handlebar θ", lw=0.8)
    ax.axhline(0.0, color="grey", lw=0.5)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("angle (degrees)")
    ax.set_title((title or "Bicycle: a balance episode") + " (a fall: |tilt| > 12°)",
                 fontsize=9)
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), frameon=False, fontsize=8)
    fig.tight_layout()
    return _save(fig, path)


def decision_maps(panels: dict, extent, names, path, title: str = "") -> Path:
    """A row of hill-car decision maps (action indices on a (speed, position) grid, row 0
    the highest speed), one panel per entry of `panels` (title -> map)."""
    from matplotlib.patches import Patch

    fig, axes = plt.subplots(1, len(panels), figsize=(3.3 * len(panels), 3.4), dpi=110,
                             squeeze=False)
    for ax, (label, actions) in zip(axes[0], panels.items(), strict=True):
        ax.imshow(_action_image(actions, names), extent=extent, aspect="auto")
        ax.set_title(label, fontsize=9)
        ax.set_xlabel("position x (m)")
    axes[0, 0].set_ylabel("speed dx/dt (m/s)")
    fig.legend(handles=[Patch(color=ACTION_COLOURS[n], label=n) for n in names
                        if n in ACTION_COLOURS], loc="lower center", ncol=len(names),
               frameon=False, fontsize=8)
    if title:
        fig.suptitle(title, fontsize=10)
    fig.tight_layout(rect=(0, 0.08, 1, 1))
    return _save(fig, path)
