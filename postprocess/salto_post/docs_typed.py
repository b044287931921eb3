#!/usr/bin/env python3
"""Find numbers in the docs that look like a run's results but are typed in
the prose, outside the blocks that salto-docs-pages generates.

A run's result is what a page should never type: it goes stale the day the
code changes, and a fifth of the README's old commits only retyped such
numbers. What counts as one here, in the text left after removing the
generated blocks, the whole generated pages, code spans and code blocks:

  - a number with a unit that a run measures (mm, Pa, m/s, MLUPS, GB/s, s, %,
    ...), or in scientific notation (6.95e-4), or a decimal with three or more
    significant digits (0.9996);
  - "N of M" (a count of checks or trials that passed).

Inputs stay typed: a scene's constants (the 40 mm pipe, 6 mm grains, the
flow rates), the paper's Table 1 (postprocess/salto_post/data/table1.csv), the tests'
thresholds. They are named in ALLOWED below, per page, each as the exact
phrase it appears in, so that the list stays short and a result that happens
to share a number with an input elsewhere is still found. Commands and key
values are in code spans and code blocks, which are skipped: they are inputs.

    salto-docs-typed [--root DIR] [PAGE ...]

prints page:line: the phrase, for each typed result, and exits 1 if any.
Standard library only.
"""
import argparse
import pathlib
import re
import sys

# Pages that a script writes whole from a record, which tests/integration/test_docs.sh
# regenerates and compares: every number on them is generated.
WHOLE_PAGES = ["docs/scaling.md", "docs/trade.md"]
# The pages checked: the README and every page of docs/ but the whole ones.

BLOCK = re.compile(r"<!-- generated: [a-z0-9_]+ -->\n.*?<!-- end -->", re.S)
FENCE = re.compile(r"^```.*?^```", re.S | re.M)
SPAN = re.compile(r"`[^`]*`")  # a code span may wrap onto the next line
LINK = re.compile(r"\]\([^)]*\)")

NUM = r"[-+]?(?:\d{1,3}(?:,\d{3})+|\d+)(?:\.\d+)?(?:e[-+]?\d+)?"
# units a run measures (and "times", a ratio of two); counts of cells, steps or
# trials are mostly a scene's or a test's own sizes (inputs) and are left out,
# which misses few results
UNITS = (r"%|mm/s|m/s|mm|Pa|N|ms|s|min|MLUPS|GB/s|MB/s|MB|GB|kB|ns|core-s|core seconds|"
         r"core-hours|L/s|m/s2|times")
RESULT = re.compile(
    rf"(?<![\w.])(?P<unit>(?:{NUM}\s*(?:-|to)\s*)?{NUM})\s*(?:{UNITS})(?![\w/])"  # with a unit
    rf"|(?<![\w.])(?P<sci>\d+\.\d+e[-+]?\d+)(?![\w.])"  # scientific notation with decimals
    rf"|(?<![\w.\-])(?P<dec>\d*\.\d+)(?![\w.])"  # a plain decimal
    rf"|(?<![\w.])(?P<count>\d+ of \d+)(?![\w.])")  # a count of what passed


def significant(number):
    """How many significant digits a number is written with (trailing zeros
    of an integer not counted: 1500 has 2, 0.50 has 2)."""
    mantissa = re.split(r"e", number.replace(",", ""))[0].lstrip("+-")
    digits = mantissa.replace(".", "").lstrip("0")
    if "." not in mantissa:
        digits = digits.rstrip("0")
    return len(digits)


def is_input(m, inputs):
    """Whether a value with a unit is Table 1's (every number of a range)."""
    unit = m.group(0)[len(m.group("unit")):].strip()
    values = [float(n.replace(",", "")) for n in re.findall(r"\d[\d,]*(?:\.\d+)?", m.group("unit"))]
    return unit in inputs and all(v in inputs[unit] for v in values)


def is_result(m):
    """Whether a match is result-like: a value with a unit written to two or
    more significant digits (one-digit values are mostly thresholds and sizes:
    within 1%, 6 mm), a plain decimal to three or more, any scientific
    notation with decimals (6.95e-4; 1e-12 is a bound), any count."""
    if m.group("unit"):
        return max(significant(n) for n in re.findall(NUM, m.group("unit"))) >= 2
    if m.group("dec"):
        return significant(m.group("dec")) >= 3
    return True


# page -> the phrases that are inputs, not results: a scene's constants, values
# derived from them or from the literature, versions. Each must still occur on
# its page (a stale entry is reported too, so the list cannot grow unseen).
# Whitespace in a phrase matches any whitespace, line breaks included.
ALLOWED = {
    "README.md": ["0.35 s"],  # the paper scenes' duration
    "docs/conduit.md": ["bed top 10.9 mm", "0.35 s", "u* = 0.0705 m/s (4.97 Pa)",  # the profile model
                        "u* = 0.0705 m/s", "maximum at 23 mm", "= 0.268",  # the outlets' theory
                        "72 mm long", "1.2 s long", "to 3 s", "each 0.1 s"],  # the periodic runs
    "docs/grains.md": ["from 0.5005 to 0.51", "Re^0.687", "15 mm above the invert",
                       "slowed 101 times"],  # test_grain's exact 1/101
    "docs/outputs.md": ["ParaView 5.11"],
    "docs/speed.md": ["2.4 GB of float64", "1.2 GB in float32",  # the kernel box's size
                      "1200 cells, 720 mm", "under 15% of the step"],  # the grain cost's scene, goal
    "docs/reliability.md": ["1500 kB"],  # the test's tmpfs
    "docs/coupling_update.md": ["first 0.25 s"],  # the command's duration
}
# The paper's Table 1 is an input on every page: its flow rates (L/s) and its
# measured and simulated heights (mm).
TABLE1 = "postprocess/salto_post/data/table1.csv"


def table1_values(root):
    """{unit: set of values} of Table 1's flow rates and heights."""
    import csv
    with open(root / TABLE1, newline="") as f:
        rows = list(csv.DictReader(line for line in f if not line.startswith("#")))
    return {"L/s": {float(r["flow_rate_l_s"]) for r in rows},
            "mm": {float(r[k]) for r in rows for k in ("measured_mm", "paper_2d_mm", "paper_3d_mm")}}


def phrase_pattern(phrase):
    return re.compile(r"\s+".join(re.escape(w) for w in phrase.split()))


def prose(text):
    """The text with generated blocks, code blocks, code spans and link
    targets blanked, line numbers kept."""
    def blank(m):
        return re.sub(r"[^\n]", " ", m.group(0))
    for pattern in (BLOCK, FENCE, SPAN, LINK):
        text = pattern.sub(blank, text)
    return text


def typed_results(text, allowed=(), inputs=None):
    """(line, phrase) of each typed result in a page's text, less the allowed
    phrases and the values of inputs ({unit: values})."""
    clean = prose(text)
    for phrase in allowed:  # blank the allowed phrases where they occur
        clean = phrase_pattern(phrase).sub(lambda m: re.sub(r"[^\n]", " ", m.group(0)), clean)
    found = []
    for n, line in enumerate(clean.splitlines(), 1):
        for m in RESULT.finditer(line):
            if is_result(m) and not (m.group("unit") and is_input(m, inputs or {})):
                found.append((n, m.group(0).strip()))
    return found


def unused_allowed(text, allowed):
    """The allowed phrases that no longer occur in the prose of the page."""
    clean = prose(text)
    return [p for p in allowed if not phrase_pattern(p).search(clean)]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("pages", nargs="*", help="pages to check (default: the docs)")
    ap.add_argument("--root", default=".", help="the salto folder (default: here)")
    a = ap.parse_args(argv)
    root = pathlib.Path(a.root)
    inputs = table1_values(root)
    bad = 0
    pages = a.pages or ["README.md"] + sorted(
        str(p.relative_to(root)) for p in (root / "docs").glob("*.md")
        if str(p.relative_to(root)) not in WHOLE_PAGES)
    for page in pages:
        path = root / page
        if not path.exists():
            continue
        text = path.read_text()
        allowed = ALLOWED.get(page, ())
        for n, s in typed_results(text, allowed, inputs):
            print(f"{page}:{n}: typed result '{s}': generate it from a record"
                  " (salto-docs-pages) or, if it is an input, allow it in salto_post/docs_typed.py")
            bad += 1
        for p in unused_allowed(text, allowed):
            print(f"{page}: allowed phrase '{p}' no longer on the page: remove it from salto_post/docs_typed.py")
            bad += 1
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
