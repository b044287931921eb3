"""The developed flow of periodic conduits, against resolution: the bed shear
from the bed's momentum exchange beside the log layer's friction velocity.

Each FOLDER is a run of a periodic conduit held at a flow rate
(input/paper/periodic-flow-*.ini). From its summary.json: the driving
acceleration g at the end of the run, the bed force and its shear (averaged over
the second half; where the run has its batches, with the largest standard error
of blocks of them: see blocking()) and u* = sqrt(tau_bed / rho).
The mean profile in the central plane, averaged along x: from the run's time
average mean.h5 (output.mean_from) where it has one, over that average's
window; otherwise, or with --snapshots, from its central-plane snapshots from
--after on (default: the second half, the window the bed force is averaged
over). Then the log law
u = u*/kappa ln(z / z0) fitted over z = h - b in [--z-low, --z-high x (the
height of the profile's maximum above the crest)], with the zero plane at the
bed's crest b as in the inflow profile model (input/profiles/README.md), and
again with the zero plane --shift lower: the spread the zero plane, which the
bed does not fix, puts on the fitted u*.

Prints the table; --json writes the numbers per run, --csv the mean profiles,
-o a PNG of the profiles (with --reference, an inflow profile CSV beside them).
"""
import argparse
import json
import pathlib

# numpy and salto_post.common (h5py) are imported where the runs are read, so
# that salto-docs-pages can make the table from the committed record with the
# standard library alone.


def mean_profile(folder, after, snapshots=False):
    """The central plane's mean profile: (scene, h, u, where it came from:
    "mean.h5" or "snapshots", the samples or snapshots averaged, the time
    the average begins). From mean.h5 unless the run has none or snapshots;
    after (s) applies to the snapshots."""
    from salto_post import common as sp
    scene = sp.read_scene(folder)
    if not snapshots and (pathlib.Path(folder) / "mean.h5").exists():
        mean = sp.read_mean(folder)
        h, u = sp.mean_plane_profile(mean, scene)
        return scene, h, u, "mean.h5", mean.samples, mean.t_from
    ny = int(scene["grid"]["cells_y"])
    snaps = [s for s in (sp.read_snapshot(p, ["velocity", "solid"]) for p in sp.list_snapshots(folder))
             if sp.plane_index(s, ny) is not None and s.time >= after - 1e-9]
    if not snaps:
        raise ValueError(f"{folder}: no central-plane snapshot from t = {after} s on")
    h, u = sp.plane_profile(snaps, scene)
    return scene, h, u, "snapshots", len(snaps), after


def analyse(folder, args):
    import numpy as np

    from salto_post import common as sp
    summary = sp.read_summary(folder)
    c, forcing, run = summary["conduit"], summary["forcing"], summary["run"]
    after = args.after if args.after is not None else c["bed_average_from"]
    scene, h, u, source, samples, after = mean_profile(folder, after, args.snapshots)
    b = sp.bed_top(scene, folder)
    dx = sp.scene_value(scene, "grid.dx")
    h_max = h[np.nanargmax(np.where(h > b, u, -np.inf))]
    z_high = args.z_high * (h_max - b)
    fits = {}
    for name, shift in (("crest", 0.0), ("shifted", args.shift * 1e-3)):
        # A profile whose maximum lies within a few cells of the crest leaves
        # the fit too few points: no log layer to read, said rather than faked.
        try:
            u_star, z0, rms, n = sp.log_law_fit(h, u, b - shift, args.z_low * 1e-3 + shift,
                                                z_high + shift)
        except ValueError as e:
            fits[name] = {"zero_plane_below_crest_mm": shift * 1e3, "u_star": None, "why": str(e)}
            continue
        fits[name] = {"zero_plane_below_crest_mm": shift * 1e3, "u_star": u_star, "z0_mm": z0 * 1e3,
                      "rms_m_per_s": rms, "points": n}
    return {
        "run": folder.name, "nodes_per_diameter": round(2 * sp.scene_value(scene, "bed.sphere_radius") / dx),
        "cells": run["cells"], "precision": summary["precision"], "steps": summary["steps"],
        "flow_rate_l_s": forcing["flow_rate"] * 1e3, "acceleration": forcing["acceleration_x"],
        "bed_shear": c["bed_shear_stress"], "u_star_bed": c["friction_velocity"],
        "bed_shear_error": c.get("bed_shear_standard_error"),
        "bed_shear_batch_correlation": c.get("bed_shear_batch_correlation"),
        "bed_shear_blocking": blocking(c.get("bed_shear_batches"), batch_lengths(c, run.get("time"))),
        "shields": c["shields"],
        "mean_density_deviation": c["mean_density_deviation_second_half"],
        "averaged_from": after, "profile_source": source, "samples": samples,
        "snapshots": samples if source == "snapshots" else 0,
        "profile_max_above_crest_mm": (h_max - b) * 1e3,
        "log_fit_window_mm": [args.z_low, z_high * 1e3], "log_law": fits,
        "profile": {"h_mm": (h * 1e3).tolist(), "u": [None if np.isnan(v) else v for v in u]},
    }


def batch_lengths(conduit, end):
    """The seconds of each batch mean of conduit's bed_shear_batches that is
    there, for a run that ended at end (s): salto splits the averaging window,
    from bed_average_from, into batches of bed_shear_batch_seconds in whole
    check intervals, the last holding what is left (src/sim.c,
    bed_batch_steps), so only the last can be shorter. None where the
    record lacks the window or the batches' length."""
    used = sum(b is not None for b in conduit.get("bed_shear_batches") or [])
    full, start = conduit.get("bed_shear_batch_seconds"), conduit.get("bed_average_from")
    if not used or full is None or start is None or end is None:
        return None
    last = min(full, end - start - (used - 1) * full)
    return [full] * (used - 1) + [last]


def blocking(batches, lengths=None, fewest=6):
    """The standard error of the mean of the batch means, and again of blocks
    of 2, 4, ... consecutive batches while fewest or more blocks remain
    (Flyvbjerg and Petersen 1989): batches shorter than the flow's memory are
    correlated and understate the error, which grows with the block until
    the blocks are independent. lengths (one per batch mean there, see
    batch_lengths; None: all equal) weight the means and the blocks, so that
    a short last batch counts for its length, as in salto's own standard
    error; an odd batch or block left at the end of a level is left out of
    the next. A list of {batches per block, blocks, error, lag-1 correlation
    of the blocks}; empty without batches."""
    values = [b for b in batches or [] if b is not None]
    weights = list(lengths) if lengths is not None else [1.0] * len(values)
    if len(weights) != len(values):
        raise ValueError(f"{len(weights)} batch lengths for {len(values)} batch means")
    rows, size = [], 1
    while len(values) >= fewest:
        n, total = len(values), sum(weights)
        mean = sum(w * v for w, v in zip(weights, values)) / total
        dev = [v - mean for v in values]
        square = sum(d * d for d in dev)
        spread = sum((w / total * d) ** 2 for w, d in zip(weights, dev))
        rows.append({"batches_per_block": size, "blocks": n,
                     "error": (spread * n / (n - 1)) ** 0.5,
                     "lag1": sum(a * b for a, b in zip(dev, dev[1:])) / square if square else 0.0})
        pairs = [(2 * k, 2 * k + 1) for k in range(n // 2)]
        values = [(weights[a] * values[a] + weights[b] * values[b]) / (weights[a] + weights[b])
                  for a, b in pairs]
        weights = [weights[a] + weights[b] for a, b in pairs]
        size *= 2
    return rows


def shear_cell(r):
    """The shear with its error: the largest of the blocked standard errors,
    the block's size and the lag-1 correlation of the batches, where the run
    has batches (records made before them do not)."""
    rows = r.get("bed_shear_blocking") or []
    if not rows:
        return f"{r['bed_shear']:.3f}"
    worst = max(rows, key=lambda b: b["error"])
    return (f"{r['bed_shear']:.3f} ± {worst['error']:.3f} ({worst['blocks']} blocks; "
            f"batches' r1 {rows[0]['lag1']:.2f})")


def u_star_cell(fit):
    return "-" if fit["u_star"] is None else f"{fit['u_star']:.4f}"


def table_rows(records):
    finest = records[-1]
    for r in records:
        fit = r["log_law"]
        yield [r["run"], f"{r['cells']:,}", r["precision"], f"{r['acceleration']:.4f}",
               shear_cell(r),
               f"{(r['bed_shear'] / finest['bed_shear'] - 1) * 100:+.1f}%", f"{r['u_star_bed']:.4f}",
               u_star_cell(fit["crest"]), u_star_cell(fit["shifted"]),
               f"{r['profile_max_above_crest_mm']:.1f}"]


def table(records):
    """The Markdown table of the runs' records."""
    lines = ["| " + " | ".join(HEAD) + " |", "|" + "---|" * len(HEAD)]
    return "\n".join(lines + ["| " + " | ".join(r) + " |" for r in table_rows(records)]) + "\n"


HEAD = ["run", "cells", "storage", "g at the end (m/s2)",
        "bed shear (Pa) ± the standard error of blocks of its batch means",
        "against the finest", "u* from the bed force (m/s)", "log-law u*, zero plane at the crest",
        "log-law u*, zero plane lowered", "profile maximum above the crest (mm)"]


def plot(records, reference, out):
    import matplotlib
    import numpy as np

    from salto_post import common as sp
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(5, 4.5))
    if reference:
        hr, ur = sp.read_profile_csv(reference)
        ax.plot(ur, hr * 1e3, "k-", lw=1.5, label=f"inflow profile ({pathlib.Path(reference).name})")
    # A handful of snapshots leaves the largest eddies in the profile: where
    # some runs have mean.h5's average over every step pair, only those are drawn.
    averaged = [r for r in records if r.get("profile_source") == "mean.h5"]
    drawn = averaged or records
    colours = matplotlib.colormaps["viridis"](np.linspace(0, 0.85, len(drawn)))
    for r, colour in zip(drawn, colours):
        h = np.array(r["profile"]["h_mm"])
        u = np.array([np.nan if v is None else v for v in r["profile"]["u"]])
        # The records made before mean.h5 have their profiles from snapshots.
        source = r.get("profile_source", "snapshots")
        what = "snapshots" if source == "snapshots" else "samples of mean.h5"
        label = f"{r['run']} ({r.get('samples', r['snapshots'])} {what} from {r['averaged_from']:.2g} s)"
        ax.plot(u, h, "o-", ms=2.5, lw=0.8, color=colour, label=label)
    ax.set_xlabel("mean streamwise velocity u [m/s]")
    ax.set_ylabel("height above the invert h [mm]")
    ax.set_ylim(0, 40)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=6.5, loc="center left")
    ax.set_title("periodic conduit, central plane: mean over x and time",
                 fontsize=9)
    fig.tight_layout()
    fig.savefig(out, dpi=120)
    print(f"wrote {out}")


def main():
    from salto_post import common
    common.cli(run)()


def run():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0],
                                     formatter_class=argparse.RawDescriptionHelpFormatter,
                                     epilog="\n".join(__doc__.splitlines()[2:]))
    parser.add_argument("folders", nargs="+", type=pathlib.Path,
                        help="periodic conduit runs, coarsest first (the last is the reference)")
    parser.add_argument("--after", type=float,
                        help="average the snapshots' profile from T s on (not mean.h5's)")
    parser.add_argument("--snapshots", action="store_true",
                        help="the profile from the snapshots even where the run has mean.h5")
    parser.add_argument("--z-low", type=float, default=0.3, metavar="MM",
                        help="the log-law fit's lowest z above the zero plane (default 0.3 mm)")
    parser.add_argument("--z-high", type=float, default=0.5, metavar="F",
                        help="its highest, as a fraction of the profile maximum's height above "
                             "the crest (default 0.5)")
    parser.add_argument("--shift", type=float, default=0.3, metavar="MM",
                        help="the lowered zero plane, below the crest (default 0.3 mm)")
    parser.add_argument("--reference", type=pathlib.Path, help="an inflow profile CSV to draw beside")
    parser.add_argument("--json", type=pathlib.Path, help="write the numbers per run")
    parser.add_argument("-o", "--output", type=pathlib.Path, help="PNG of the mean profiles")
    args = parser.parse_args()
    records = [analyse(f, args) for f in args.folders]
    print(table(records), end="")
    if args.json:
        args.json.write_text(json.dumps(records, indent=1) + "\n")
        print(f"wrote {args.json}")
    if args.output:
        plot(records, args.reference, args.output)


if __name__ == "__main__":
    main()
