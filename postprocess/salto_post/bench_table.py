#!/usr/bin/env python3
"""The speed tables of docs/speed.md from make bench's build/bench.json, so that the
figures in docs/speed.md are the measured ones, not copies typed by hand.

    salto-bench-table [build/bench.json]
"""
import argparse
import json


def kernel_table(bench):
    """Markdown: every operator and precision, 1 and 2 ranks, against the roofline."""
    rows = {}
    for k in bench["kernels"]:
        rows.setdefault((k["operator"], k["storage"]), {})[k["ranks"]] = k
    lines = ["| operator | storage | 1 rank MLUPS | of roofline | 2 ranks MLUPS | of roofline |",
             "|----------|---------|--------------|-------------|---------------|-------------|"]
    for (op, storage), by_ranks in rows.items():
        one, two = by_ranks[1], by_ranks[2]
        name = {"double": "float64", "single": "float32"}[storage]
        lines.append(f"| {op} | {name} | {one['sweep_mlups']:.1f} | {one['fraction']:.2f} | "
                     f"{two['sweep_mlups']:.1f} | {two['fraction']:.2f} |")
    return "\n".join(lines)


def speedup_table(bench):
    """Markdown: float32 over float64 sweep MLUPS per operator and ranks."""
    mlups = {(k["operator"], k["storage"], k["ranks"]): k["sweep_mlups"] for k in bench["kernels"]}
    ops = list(dict.fromkeys(k["operator"] for k in bench["kernels"]))
    lines = ["| operator | 1 rank | 2 ranks |", "|----------|--------|---------|"]
    for op in ops:
        r = [mlups[(op, "single", n)] / mlups[(op, "double", n)] for n in (1, 2)]
        lines.append(f"| {op} | {r[0]:.2f} | {r[1]:.2f} |")
    return "\n".join(lines)


def scene_table(bench):
    """Markdown: a whole step of the paper scenes and where its time goes."""
    lines = ["| scene | MLUPS (fluid cells) | MLUPS (all cells) | sweeps | boundaries | halo wait "
             "| grains | output | checks | bytes/cell |",
             "|-------|------|------|------|------|------|------|------|------|------|"]
    for s in bench["paper_scenes"]:
        lines.append(f"| {s['scene']} | {s['mlups_fluid']:.1f} | {s['mlups_cells']:.1f} | "
                     f"{s['sweeps_share']:.3f} | {s['boundaries_share']:.3f} | "
                     f"{s['halo_wait_share']:.3f} | {s['grains_share']:.3f} | "
                     f"{s['output_share_at_cadence']:.3f} | {s['checks_share']:.3f} | "
                     f"{s['bytes_per_cell']:.0f} |")
    return "\n".join(lines)


def grain_cost_table(bench):
    """Markdown: the grains' part of a whole coupled step with 1 to 1000 grains;
    a line saying so where the record predates those rows."""
    rows = bench.get("grain_cost")
    if not rows:
        return "Not measured yet: this bench.json predates `make bench`'s `grain_cost` rows."
    lines = ["| grains | ranks | cells along x | MLUPS (fluid cells) | grains' share of the step "
             "| their own work | the root's part of it |",
             "|--------|-------|------|------|------|------|------|"]
    for r in rows:
        lines.append(f"| {r['grains']} | {r['ranks']} | {r['cells_x']} | {r['mlups_fluid']:.2f} | "
                     f"{r['grains_share']:.3f} | {r['grains_work_share']:.3f} | "
                     f"{r['grains_root_work_share']:.2f} |")
    return "\n".join(lines)


def bandwidth_line(bench):
    """One sentence: the probe's in-place roofline on 1 and 2 ranks."""
    bw = {b["ranks"]: b for b in bench["bandwidth"]}
    return (f"The roofline: the faster of the probe's two 19-stream in-place updates, "
            f"{bw[1]['inplace_roofline']:.1f} GB/s on 1 rank and {bw[2]['inplace_roofline']:.1f} GB/s on 2 "
            f"(all 19 streams in one loop: {bw[1]['update19']:.1f} and {bw[2]['update19']:.1f}; "
            f"one stream at a time: {bw[1]['update1x19']:.1f} and "
            f"{bw[2]['update1x19']:.1f}). Features a scene lacks cost it "
            f"{bench['absent_features_share']:.1e} of its step.")


def lbmpy_table(bench):
    """Markdown: salto's BGK sweep beside lbmpy's generated AA kernel, same run."""
    lines = ["| storage | ranks | salto MLUPS | lbmpy AA MLUPS | ratio | roofline MLUPS |",
             "|---------|-------|-------------|----------------|-------|----------------|"]
    for r in bench.get("against_lbmpy", []):
        name = {"double": "float64", "single": "float32"}[r["storage"]]
        lines.append(f"| {name} | {r['ranks']} | {r['salto_sweep_mlups']:.1f} | "
                     f"{r['lbmpy_aa_mlups']:.1f} | {r['ratio']:.2f} | {r['roofline_mlups']:.1f} |")
    return "\n".join(lines)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("bench", nargs="?", default="build/bench.json", help="make bench's record")
    with open(ap.parse_args(argv).bench) as f:
        bench = json.load(f)
    print(bandwidth_line(bench), end="\n\n")
    print(kernel_table(bench), end="\n\n")
    print(speedup_table(bench), end="\n\n")
    print(lbmpy_table(bench), end="\n\n")
    print(scene_table(bench), end="\n\n")
    print(grain_cost_table(bench))


if __name__ == "__main__":
    main()
