"""salto_post.bench_table: docs/speed.md's tables from bench.json."""
from salto_post import bench_table


def kernel(op, storage, ranks, mlups, fraction):
    return {"operator": op, "storage": storage, "ranks": ranks, "sweep_mlups": mlups,
            "fraction": fraction}


BENCH = {
    "bandwidth": [{"ranks": 1, "update19": 20.0, "update1x19": 18.0, "inplace_roofline": 20.0},
                  {"ranks": 2, "update19": 36.0, "update1x19": 40.0, "inplace_roofline": 40.0}],
    "against_lbmpy": [{"storage": "double", "ranks": 1, "salto_sweep_mlups": 66.0,
                       "lbmpy_aa_mlups": 60.0, "ratio": 1.1, "roofline_mlups": 65.8}],
    "absent_features_share": 1.5e-5,
    "kernels": [kernel("bgk", "double", 1, 60.0, 0.9), kernel("bgk", "double", 2, 120.0, 0.91),
                kernel("bgk", "single", 1, 114.0, 0.85), kernel("bgk", "single", 2, 252.0, 0.95)],
    "paper_scenes": [{"scene": "q0.84-d10", "mlups_fluid": 50.0, "mlups_cells": 75.0,
                      "sweeps_share": 0.7, "boundaries_share": 0.2, "halo_wait_share": 0.03,
                      "grains_share": 0.02, "output_share_at_cadence": 0.01,
                      "checks_share": 0.013, "bytes_per_cell": 301.6}],
}


def test_kernel_rows_name_the_precision_and_carry_both_rank_counts():
    rows = bench_table.kernel_table(BENCH).splitlines()[2:]
    assert rows == ["| bgk | float64 | 60.0 | 0.90 | 120.0 | 0.91 |",
                    "| bgk | float32 | 114.0 | 0.85 | 252.0 | 0.95 |"]


def test_speedup_is_float32_over_float64():
    # 114 / 60 = 1.90 on 1 rank, 252 / 120 = 2.10 on 2.
    assert bench_table.speedup_table(BENCH).splitlines()[2] == "| bgk | 1.90 | 2.10 |"


def test_scene_row_and_bandwidth_line():
    row = bench_table.scene_table(BENCH).splitlines()[2]
    assert row.startswith("| q0.84-d10 | 50.0 | 75.0 | 0.700 | 0.200 | 0.030 |")
    assert row.endswith("| 302 |")
    line = bench_table.bandwidth_line(BENCH)
    assert "20.0 GB/s on 1 rank and 40.0 GB/s on 2" in line  # the better probe on each
    assert "one loop: 20.0 and 36.0; one stream at a time: 18.0 and 40.0" in line


def test_lbmpy_row():
    assert bench_table.lbmpy_table(BENCH).splitlines()[2] == "| float64 | 1 | 66.0 | 60.0 | 1.10 | 65.8 |"


def test_grain_cost_rows_and_a_record_without_them():
    rows = [{"grains": 1000, "ranks": 2, "cells_x": 1200, "mlups_fluid": 3.456,
             "grains_share": 0.5, "grains_work_share": 0.25, "grains_root_work_share": 0.52}]
    table = bench_table.grain_cost_table({**BENCH, "grain_cost": rows})
    assert table.splitlines()[2] == "| 1000 | 2 | 1200 | 3.46 | 0.500 | 0.250 | 0.52 |"
    assert bench_table.grain_cost_table(BENCH).startswith("Not measured yet")
