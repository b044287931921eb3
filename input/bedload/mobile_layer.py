#!/usr/bin/env python3
"""Writes mobile_layer.csv, the 100 grains of the bed-load scenes: two layers
of 5 rows by 10 grains, 7.2 mm apart, in the 72 mm periodic conduit
(input/paper/periodic-q0.58-d10.ini's box, pipe and two-layer bed), the
lower layer's centres a contact gap and half a millimetre above touching the
bed's top, the upper a grain spacing above it, alternate rows and the upper
layer shifted half a spacing along x. They fall onto the bed in the first
milliseconds. Run from the repository root: input/bedload/mobile_layer.py.

--copies N writes N such layers end to end, for a conduit N times as long
(make bench's 1,000 grains in 720 mm: --copies 10 --out FILE). Standard
library only, so that make bench needs no venv for it."""
import argparse
import math
import pathlib

BOX_Y = 67 * 0.6          # mm, cells_y dx
PIPE_D, BED_R, GAP = 40.0, 3.0, 0.6
GRAIN_R, SPACING, LENGTH = 3.0, 7.2, 72.0
INVERT = (67 * 0.6 - PIPE_D) / 2
BED_TOP = INVERT + 2 * BED_R + 2 * BED_R * math.sqrt(2 / 3)   # two hexagonal layers


def layer(z, shift, copies):
    axis = BOX_Y / 2
    reach = PIPE_D / 2 - GRAIN_R - GAP
    half = math.sqrt(reach**2 - (z - axis) ** 2)
    rows = [k * SPACING for k in range(-2, 3)]
    assert all(abs(y) <= half for y in rows), "a row reaches the pipe's wall"
    return [((shift + SPACING * (i + 0.5 * (j % 2))) % (copies * LENGTH), axis + y, z)
            for j, y in enumerate(rows) for i in range(10 * copies)]


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--copies", type=int, default=1,
                    help="layers end to end along x, each 72 mm (default 1)")
    ap.add_argument("--out", type=pathlib.Path,
                    default=pathlib.Path(__file__).with_name("mobile_layer.csv"),
                    help="the CSV to write (default: mobile_layer.csv beside this script)")
    args = ap.parse_args()
    if args.copies < 1:
        ap.error(f"--copies must be at least 1, not {args.copies}")
    z1 = BED_TOP + GRAIN_R + GAP + 0.5
    grains = layer(z1, 0.0, args.copies) + layer(z1 + SPACING, 0.5 * SPACING, args.copies)
    with open(args.out, "w") as f:
        f.write("x_mm,y_mm,z_mm\n# written by input/bedload/mobile_layer.py\n")
        f.writelines(f"{x:.4f},{y:.4f},{z:.4f}\n" for x, y, z in grains)


if __name__ == "__main__":
    main()
