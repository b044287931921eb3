#!/usr/bin/env python3
"""Fill the generated blocks of the docs from the runs' records, so that no
number in them is typed by hand.

A page marks a block as

    <!-- generated: NAME -->
    ...
    <!-- end -->

and NAME's generator below writes what lies between, from a committed record:
docs/bench.json (make bench's build/bench.json, copied), docs/runs/make_run.log
(the output of `make run`), docs/runs/table1-coarse.csv (`salto-sweep report` of
input/paper/table1-coarse.sweep), docs/runs/release_ensemble.csv (the same of
input/paper/release_ensemble.sweep), docs/runs/resolution/*.json (the summary.json of
one paper scene at each resolution, named SCENE.json) and
docs/runs/resolution/trajectory.csv (salto-trajectory-convergence --csv of
those runs), docs/runs/precision/trajectory.csv (the same of one scene in float32 and
float64), docs/runs/periodic/ (the periodic conduit's summary.json and
salto-saltation-stats --table-csv of it), docs/runs/table1/*.json (the summary.json of the
paper's scenes at the other flow rates, named SCENE.json), docs/trade.csv (jobs/trade.sh's
trade.csv: docs/accuracy.md's table and the whole of docs/trade.md, as salto-pareto writes
it), docs/runs/coupling/tables.md (tests/validation/coupling_tables.sh, make validate),
docs/runs/settling/settling.csv and couplings.csv (jobs/settling_convergence.sh and
jobs/settling_couplings.sh), docs/runs/coupling_update.csv (jobs/coupling_update.sh),
docs/runs/contacts.csv (jobs/contacts.sh), docs/runs/pipe_poiseuille.csv (the trade.csv of
tests/integration/test_pipe_poiseuille.sh's runs) and docs/runs/outlet.txt (the figures line of
build/unit/test_outlet), docs/runs/contact_models.txt (test_grain's figures of
test_contact_models), docs/runs/periodic-flow/developed.json (salto-developed-flow
--json), docs/runs/bed-shear/*.json (the summary.json of the paper scene without its
grain at each resolution), docs/runs/bedload/transport.csv (salto-transport --table-csv
of the bed-load runs); docs/runs/README.md names the command that made each.
`make docs` rewrites the blocks; with --check
nothing is written and the exit status is 1 if any block differs from what its
record gives (tests/integration/test_docs.sh), naming the page and block. Standard library
only.

    salto-docs-pages [--check] [--root DIR]
"""
import argparse
import csv
import json
import pathlib
import re
import sys

from salto_post import bed_shear, bench_table, developed_flow, ensemble, pareto, settling



def pages(root):
    """The README and every page of docs/: a block on any of them is filled,
    so a new page needs no list to be checked."""
    return ["README.md"] + sorted(str(p.relative_to(root)) for p in (root / "docs").glob("*.md"))


# Pages that a script writes whole from a record: page -> its text.
WHOLE_PAGES = {
    "docs/trade.md": lambda r: trade_page(r),
}
BLOCK = re.compile(r"(<!-- generated: ([a-z0-9_]+) -->\n)(.*?)(<!-- end -->)", re.S)


def make_run(root):
    """The output of make run: the derived lattice, the first and last progress
    lines and everything measured at the end."""
    lines = (root / "docs/runs/make_run.log").read_text().splitlines()
    steps = [k for k, line in enumerate(lines) if line.startswith("step ")]
    keep = [line for k, line in enumerate(lines)
            if not line.startswith("step ") or k in (steps[0], steps[-1])]
    first = keep.index(lines[steps[0]])
    keep.insert(first + 1, "...")
    return "```\n" + "\n".join(keep) + "\n```\n"


def table1_coarse(root):
    """The coarse Table 1 sweep: every reading of the hop height beside the measured one."""
    with open(root / "docs/runs/table1-coarse.csv", newline="") as f:
        rows = list(csv.DictReader(f))

    def mm(v):
        return f"{float(v):.1f}" if v else "-"

    lines = ["| Q (L/s) | inner bounce (mm) | measured, Table 1 (mm) | rebounds | bed contacts |"
             " release flight (mm) | after the first contact (mm) | highest (mm) | Shields | wall (s) |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {float(r['q']):.2f} | {mm(r['saltation.hop_height_max_mm'])} |"
                     f" {mm(r['saltation.table1_mm'])} | {r['saltation.rebounds']} |"
                     f" {r['saltation.bed_contacts']} | {mm(r['saltation.release_flight_max_mm'])} |"
                     f" {mm(r['saltation.after_first_contact_max_mm'])} |"
                     f" {mm(r['saltation.highest_mm'])} | {float(r['conduit.shields']):.3f} |"
                     f" {float(r['run.wall_seconds']):.0f} |")
    return "\n".join(lines) + "\n"


def bench(root):
    return json.loads((root / "docs/bench.json").read_text())


def bed_shear_runs(root):
    """(name, summary) of the paper scene's fluid-only runs of docs/runs/bed-shear/."""
    return [bed_shear.read(p) for p in sorted((root / "docs/runs/bed-shear").glob("*.json"))]


def periodic_flow(root):
    """The periodic conduit's flow (its summary.json): the controller's flow
    rate and acceleration, the developed bed shear."""
    with open(root / "docs/runs/periodic/summary.json") as f:
        s = json.load(f)
    fo, c = s["forcing"], s["conduit"]
    return ("| target (L/s) | flow rate (L/s) | acceleration (m/s2) | within 1% since (s) |"
            " bed shear (Pa) | u* (m/s) | Shields |\n|---|---|---|---|---|---|---|\n"
            f"| {1e3 * fo['flow_rate_target']:.3f} | {1e3 * fo['flow_rate']:.4f} |"
            f" {fo['acceleration_x']:.4f} | {fo['settled_from']:.3g} | {c['bed_shear_stress']:.3f} |"
            f" {c['friction_velocity']:.4f} | {c['shields']:.4f} |\n")


def table1_resolution(root):
    """Every reading of the hop height of the paper's scenes (the scenes'
    release) per flow rate and resolution, beside Table 1 (postprocess/salto_post/
    data/table1.csv): one row per run of docs/runs/table1/ and docs/runs/resolution/."""
    with open(ensemble.TABLE1, newline="") as f:
        table = list(csv.DictReader(line for line in f if not line.startswith("#")))
    runs = []
    for folder in ("docs/runs/table1", "docs/runs/resolution"):
        for path in sorted((root / folder).glob("*.json")):
            with open(path) as f:
                runs.append(json.load(f))
    rows = []
    for s in runs:
        q = 1e3 * s["conduit"]["flow_rate_profile"]
        t = min(table, key=lambda r: abs(float(r["flow_rate_l_s"]) - q))
        d = 6e-3 / s["lattice"]["dx"]  # the paper's 6 mm grain
        rows.append((q, d, s, t))

    def mm(v):
        return "-" if v is None else f"{v:.1f}"

    lines = ["| Q (L/s) | nodes per diameter | storage | rebounds | inner bounce (mm) |"
             " after the first contact (mm) | highest (mm) | measured (mm) | the paper's 3D (mm) |",
             "|---|---|---|---|---|---|---|---|---|"]
    for q, d, s, t in sorted(rows, key=lambda r: (r[0], r[1])):
        sa = s["saltation"]
        lines.append(f"| {q:.2f} | {d:.0f} | {s['precision']} | {sa['rebounds']} |"
                     f" {mm(sa['hop_height_max_mm'])} | {mm(sa['after_first_contact_max_mm'])} |"
                     f" {mm(sa['highest_mm'])} | {float(t['measured_mm']):.1f} |"
                     f" {float(t['paper_3d_mm']):.1f} |")
    return "\n".join(lines) + "\n"


def contact_models(root):
    """What each contact model reproduces: test_grain's test_contact_models
    figures (docs/runs/contact_models.txt: its lines for the three models)."""
    normal = re.compile(r"\] (\w+) +e = ([0-9.]+): head-on pair ([0-9.]+), on the floor ([0-9.]+) "
                        r".*the model's own ([0-9.]+)")
    oblique = re.compile(r"\] (\w+) +oblique on the (\w+), e ([0-9.]+), mu [0-9.]+: psi 5 \(sliding\): "
                         r"J_t/\(mu J_n\) ([0-9.]+), g_t after/before [-+0-9.]+; psi 0.5 \(sticking\): "
                         r"J_t/\(mu J_n\) [0-9.]+, g_t after/before ([-+0-9.]+)")
    rows, slide = [], {}
    for line in (root / "docs/runs/contact_models.txt").read_text().splitlines():
        m = normal.search(line)
        if m:
            rows.append(m.groups())
        m = oblique.search(line)
        if m:
            slide[(m.group(1), m.group(2), m.group(3))] = (m.group(4), m.group(5))
    out = ["| model | e | head-on pair | on the floor | the model's own | sliding: J_t / (mu J_n), floor, bed sphere "
           "| sticking: slip after / before, floor, bed sphere |",
           "|---|---|---|---|---|---|---|"]
    for model, e, pair, floor, own in rows:  # the oblique impacts at one e
        f, b = slide.get((model, "floor", e)), slide.get((model, "bed", e))
        oblique_cells = f"{f[0]}, {b[0]} | {f[1]}, {b[1]}" if f and b else "- | -"
        out.append(f"| {model} | {e} | {pair} | {floor} | {own} | {oblique_cells} |")
    return "\n".join(out) + "\n"


def csv_table(path):
    """A CSV as a Markdown table, its first row the heading."""
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    lines = ["| " + " | ".join(rows[0]) + " |", "|" + "---|" * len(rows[0])]
    lines += ["| " + " | ".join(r) + " |" for r in rows[1:]]
    return "\n".join(lines) + "\n"


def trade_fronts(root):
    """The trade's rows and fronts, from docs/trade.csv."""
    return pareto.fronts(pareto.read_trade(root / "docs/trade.csv"))


def trade_page(root):
    """docs/trade.md as pareto.py --table writes it, the figure beside it."""
    good, by_case = trade_fronts(root)
    return pareto.page("trade.csv", good, by_case, "trade.png")


def trade_best(root):
    """Per case and resolution, the most accurate run of the trade with its
    cost, marked where a cheaper run of the case is as accurate (dominated)."""
    good, by_case = trade_fronts(root)
    resolutions = sorted({r["resolution"] for r in good})
    lines = ["| case | " + " | ".join(str(n) for n in resolutions) + " |",
             "|------|" + "----|" * len(resolutions)]
    for case, (rows, front) in by_case.items():
        keys = pareto.varying(rows)
        cells = []
        for n in resolutions:
            at = [r for r in rows if r["resolution"] == n]
            if not at:
                cells.append("-")
                continue
            best = min(at, key=lambda r: (r["error"], r["core_seconds"]))
            cost = best["core_seconds"]
            cell = (f"{pareto.setting_label(best, keys)}: {best['error']:.2g},"
                    f" {cost:.0f} core-s" if cost >= 10 else
                    f"{pareto.setting_label(best, keys)}: {best['error']:.2g}, {cost:.2g} core-s")
            cells.append(cell if best in front else f"({cell}, dominated)")
        lines.append(f"| {case} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def trade_cost(root):
    """What a cell update cost a core, per case of the trade (its range over the
    runs of at least a core-second, whose timing is not noise)."""
    good, by_case = trade_fronts(root)
    parts = []
    for case, (rows, _) in by_case.items():
        ns = [1e9 * r["core_seconds"] / (r["cells"] * r["steps"]) for r in rows if r["core_seconds"] >= 1]
        if ns:
            parts.append(f"{case} {min(ns):.0f}-{max(ns):.0f} ns" if round(min(ns)) != round(max(ns))
                         else f"{case} {min(ns):.0f} ns")
    return ("A cell update cost a core, over the trade's runs of a core-second or more: "
            + ", ".join(parts) + ".\n")


def record_text(path):
    """A record that is already the block's text (a script's Markdown)."""
    text = path.read_text()
    return text if text.endswith("\n") else text + "\n"


def settling_table(root):
    return settling.table(settling.read_csv(root / "docs/runs/settling/settling.csv"))


def settling_couplings(root):
    """Each coupling's terminal velocity against Stokes-HSA (the reference in the CSV)."""
    with open(root / "docs/runs/settling/couplings.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    ref = float(rows[0]["reference_mm_s"])
    lines = [f"Stokes with the Hasimoto-Sangani-Acrivos factor: {ref:g} mm/s.", "",
             "| coupling | terminal velocity (mm/s) | against Stokes-HSA |", "|---|---|---|"]
    for r in rows:
        if r["diverged_at_step"]:
            lines.append(f"| {r['coupling']} | diverged at step {r['diverged_at_step']} | - |")
        else:
            v = float(r["terminal_velocity_mm_s"])
            lines.append(f"| {r['coupling']} | {v:.4f} | {100 * (v / ref - 1):+.1f}% |")
    return "\n".join(lines) + "\n"


def coupling_update(root):
    """jobs/coupling_update.sh's table, from its CSV."""
    with open(root / "docs/runs/coupling_update.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    lines = ["| update | operator | run | force ringing (N) | weight in water (N) | first hop (mm) |",
             "|---|---|---|---|---|---|"]
    for r in rows:
        hop = "-" if r["hop_height_mm"] in ("", "null") else f"{float(r['hop_height_mm']):.1f}"
        lines.append(f"| {r['update']} | {r['operator']} | {r['status']} | {r['ringing_N']} |"
                     f" {r['weight_N']} | {hop} |")
    return "\n".join(lines) + "\n"


def pipe_poiseuille(root):
    """Hagen-Poiseuille's L2 error per wall scheme and pipe diameter, and the
    observed orders between successive diameters (docs/runs/pipe_poiseuille.csv,
    the trade.csv of tests/integration/test_pipe_poiseuille.sh's runs)."""
    import math
    rows = pareto.read_trade(root / "docs/runs/pipe_poiseuille.csv")
    sizes = sorted({r["resolution"] for r in rows})
    names = {"halfway": "halfway (staircase)", "interpolated": "interpolated (Bouzidi)"}
    lines = ["| walls | " + " | ".join(f"D = {n}" for n in sizes) + " | order |",
             "|-------|" + "--------|" * len(sizes) + "-------|"]
    for walls in ("halfway", "interpolated"):
        e = {r["resolution"]: r["error"] for r in rows if r["walls"] == walls}
        orders = [math.log(e[a] / e[b]) / math.log(b / a) for a, b in zip(sizes, sizes[1:])]
        mean = math.log(e[sizes[0]] / e[sizes[-1]]) / math.log(sizes[-1] / sizes[0])
        lines.append(f"| {names[walls]} | " + " | ".join(f"{e[n]:.2e}" for n in sizes) + " | "
                     + ", ".join(f"{o:.2f}" for o in orders) + f" (mean {mean:.2f}) |")
    return "\n".join(lines) + "\n"


def outlet(root):
    """The outlet reflections that build/unit/test_outlet prints
    (docs/runs/outlet.txt)."""
    text = (root / "docs/runs/outlet.txt").read_text()
    m = re.search(r"extrapolation ([0-9.]+), Zou-He \(density 1\) ([0-9.]+), convective ([0-9.]+)", text)
    t = re.search(r"theory for both extrapolating outlets: ([0-9.]+)", text)
    ext, zou, conv = m.groups()
    return ("| outlet | reflected |\n|--------|-----------|\n| closed end (bounce-back) | 1 (by definition) |\n"
            f"| Zou-He, density 1 | {zou} (inverted: a pressure node) |\n| extrapolation (Eq. 7) | {ext} |\n"
            f"| convective | {conv} |\n| normal-incidence theory, (sqrt 3 - 1)/(sqrt 3 + 1) | {t.group(1)} |\n")


def snapshot_write(root):
    """make bench's snapshot write bandwidth (docs/bench.json)."""
    s = bench(root)["snapshot_write"]
    return (f"A snapshot costs {s['bandwidth_mb_s']} MB/s of field data on {s['ranks']} ranks here"
            f" ({s['snapshots']} float32 snapshots of {s['cells']:,} cells, {s['bytes'] / 1e6:.0f} MB in all,"
            f" {s['seconds']:.2f} s: computing, writing and XDMF; `tests/bench/snapshots.sh`,"
            " part of `make bench`).\n")


STABILITY_FLOOR = 1e-5  # the bisection's lowest tau - 1/2 (jobs/stability_map.sh)
FLOOR_TEXT = "1e-5"
OPERATOR_NAMES = {"bgk": "BGK", "trt": "TRT", "mrt": "MRT", "regularized": "regularized"}


def stability_rows(root, case):
    """The rows of one case of the committed stability map (input/stability_map.csv)."""
    with open(root / "input/stability_map.csv", newline="") as f:
        return [r for r in csv.DictReader(line for line in f if not line.startswith("#"))
                if r["case"] == case]


def pipe_unstable_at(root):
    """(operator, C, Mach) -> the largest tau - 1/2 of the pipe map's runs that
    diverged (docs/runs/stability/pipe_runs.csv), where one did."""
    worst = {}
    with open(root / "docs/runs/stability/pipe_runs.csv", newline="") as f:
        for r in csv.DictReader(f):
            if r["result"] == "unstable":
                key = (r["operator"], float(r["smagorinsky"]), float(r["mach"]))
                worst[key] = max(worst.get(key, 0.0), float(r["tau_minus_half"]))
    return worst


def stability_table(root, case):
    """The map of one case: each operator's smallest stable tau and the grid
    Reynolds number U dx / nu it allows; a case stable at the bisection's
    floor is marked so (its limit is there or lower)."""
    unstable = pipe_unstable_at(root) if case == "pipe" else None
    head = ["operator", "Smagorinsky C", "Mach", "tau_min - 1/2", "max U dx / nu", "steps"]
    if unstable is not None:
        head.insert(4, "unstable at")
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for r in stability_rows(root, case):
        x = float(r["tau_min"]) - 0.5
        floor = x <= STABILITY_FLOOR * 1.0001
        cells = [OPERATOR_NAMES.get(r["operator"], r["operator"]), r["smagorinsky"], r["mach"],
                 f"<= {FLOOR_TEXT}" if floor else f"{x:.3g}",
                 (">= " if floor else "") + f"{float(r['grid_reynolds_max']):.3g}", r["steps"]]
        if unstable is not None:
            u = unstable.get((r["operator"], float(r["smagorinsky"]), float(r["mach"])))
            cells.insert(4, "-" if floor or u is None else f"{u:.3g}")
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


GENERATORS = {
    "contact_models": contact_models,
    "bed_shear": lambda r: bed_shear.table(bed_shear_runs(r)),
    "trajectory_convergence": lambda r: csv_table(r / "docs/runs/resolution/trajectory.csv"),
    "float32_trajectory": lambda r: csv_table(r / "docs/runs/precision/trajectory.csv"),
    "periodic_saltation": lambda r: csv_table(r / "docs/runs/periodic/saltation.csv"),
    "periodic_flow": periodic_flow,
    "bedload_transport": lambda r: csv_table(r / "docs/runs/bedload/transport.csv"),
    "developed_flow": lambda r: developed_flow.table(
        json.loads((r / "docs/runs/periodic-flow/developed.json").read_text())),
    "table1_resolution": table1_resolution,
    "make_run": make_run,
    "table1_coarse": table1_coarse,
    "release_ensemble": lambda r: ensemble.table(ensemble.read_rows(r / "docs/runs/release_ensemble.csv"),
                                                 ensemble.read_table1()),
    "bandwidth": lambda r: bench_table.bandwidth_line(bench(r)) + "\n",
    "kernels": lambda r: bench_table.kernel_table(bench(r)) + "\n",
    "float32_speedup": lambda r: bench_table.speedup_table(bench(r)) + "\n",
    "against_lbmpy": lambda r: bench_table.lbmpy_table(bench(r)) + "\n",
    "paper_step": lambda r: bench_table.scene_table(bench(r)) + "\n",
    "grain_cost": lambda r: bench_table.grain_cost_table(bench(r)) + "\n",
    "snapshot_write": snapshot_write,
    "trade_best": trade_best,
    "trade_cost": trade_cost,
    "coupling_tables": lambda r: record_text(r / "docs/runs/coupling/tables.md"),
    "settling": settling_table,
    "settling_couplings": settling_couplings,
    "coupling_update": coupling_update,
    "contacts": lambda r: csv_table(r / "docs/runs/contacts.csv"),
    "pipe_poiseuille": pipe_poiseuille,
    "outlet": outlet,
    "signal_figures": lambda r: record_text(r / "docs/runs/signal_figures.md"),
    "stability_taylor_green": lambda r: stability_table(r, "taylor_green"),
    "stability_pipe": lambda r: stability_table(r, "pipe"),
}


def write(path, text, new, check):
    """Replace a page by its new text, atomically, unless checking."""
    if not check and new != text:
        tmp = path.with_name(path.name + ".tmp")
        tmp.write_text(new)
        tmp.replace(path)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--check", action="store_true", help="write nothing; exit 1 if a block is stale")
    ap.add_argument("--root", default=".", help="the salto folder (default: here)")
    a = ap.parse_args()
    root = pathlib.Path(a.root)
    stale = []
    for page in pages(root):
        path = root / page
        text = path.read_text()

        def fill(m):
            name = m.group(2)
            if name not in GENERATORS:
                sys.exit(f"salto-docs-pages: {page}: unknown generated block '{name}'")
            body = GENERATORS[name](root)
            if body != m.group(3):
                stale.append(f"{page}: block '{name}'")
            return m.group(1) + body + m.group(4)

        new = BLOCK.sub(fill, text)
        write(path, text, new, a.check)
    for page, make in WHOLE_PAGES.items():
        path = root / page
        text, new = path.read_text(), make(root)
        if new != text:
            stale.append(page)
        write(path, text, new, a.check)
    if a.check and stale:
        print("salto-docs-pages: stale (run make docs): " + "; ".join(stale), file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
