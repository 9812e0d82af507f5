"""sizes.png: the statistics of the beds side by side (sizes.py) against 2R/D, the share of the bed's width
one sphere takes, which the share of spheres at the wall follows. One line per m, coloured by m; a bar is
the pooled seed-to-seed standard deviation over the square root of the seeds behind the point. A statistic
converged in bed size is flat; extrapolated to 2R/D = 0 it is the value of an unbounded bed."""
from __future__ import annotations

from .plotting import colour_by_m, pyplot
from .sizes import TITLES

PANELS = ("onset", "rho_c", "rho_bulk_onset", "rho_wall_onset", "Z_c", "Z_network_onset", "theta", "beta",
          "K_over_kappa", "crystalline_final", "forces_pp_alpha_first", "forces_pp_alpha_last",
          "fabric_strong_a20_last", "fabric_all_a20_last")


def sizes_vs_wall_share(summary, path) -> bool:
    """Draw the figure when the summary compares beds; False (nothing drawn) otherwise."""
    comparison = summary.get("sizes")
    if not comparison:
        return False
    plt = pyplot()
    share = {b["bed"]: 1.0 / b["D_over_2R"] for b in comparison["beds"]}
    colour = colour_by_m(plt, [entry["m"] for entry in comparison["by_m"]])
    columns = 7
    rows = (len(PANELS) + columns - 1) // columns
    fig, axes = plt.subplots(rows, columns, figsize=(3.2 * columns, 2.8 * rows), squeeze=False)
    for ax, key in zip(axes.flat, PANELS):
        std = comparison["pooled_seed_std"].get(key)
        for entry in comparison["by_m"]:
            points = [(share[bed], value) for bed, stats in entry["beds"].items()
                      if (value := stats.get(key)) is not None]
            if not points:
                continue
            points.sort()
            x = [p for p, _ in points]
            y = [v["mean"] for _, v in points]
            bars = None if std is None else [std / v["n"] ** 0.5 for _, v in points]
            ax.errorbar(x, y, yerr=bars, fmt="o-", ms=3, lw=1, capsize=2, color=colour(entry["m"]),
                        label=f"m = {entry['m']:g}")
        ax.set_title(TITLES[key], fontsize=9)
        ax.set_xlabel("2R/D")
        ax.set_xlim(left=0.0)
    for ax in list(axes.flat)[len(PANELS):]:
        ax.set_visible(False)
    if axes.flat[0].get_legend_handles_labels()[0]:
        axes.flat[0].legend(fontsize=6, ncol=3, loc="best")
    fig.suptitle("the beds side by side: " + ", ".join(f"{b['bed']} (D/2R {b['D_over_2R']:.1f})"
                                                         for b in comparison["beds"]))
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return True
