#!/usr/bin/env bash
# make bench: memory bandwidth, the sweep's MLUPS per collision operator and
# precision on 1 and 2 ranks against the roofline of its access pattern, a
# whole step of the coarse and the full paper scene with where its time goes,
# what the features a scene lacks cost it, the memory per cell, the
# snapshot write bandwidth on 2 ranks, the grain step alone and the grains'
# part of a coupled step with 1 to 1000 grains. Prints a table; writes
# build/bench.json.
set -u
BUILD=${BUILD:-build}
MPIRUN=${SALTO_MPIRUN:-mpirun --oversubscribe --allow-run-as-root}
OUT="$BUILD/bench"
mkdir -p "$OUT"
json="$BUILD/bench.json"

field() { sed -n "s/.*\"$1\": \([-0-9.e+]*\).*/\1/p" "$2" | head -1; }
calc() { awk "BEGIN { printf \"%.4g\", $1 }"; }

echo "== memory bandwidth (GB/s, summed over the ranks, 3 GiB per rank)"
for np in 1 2; do
  $MPIRUN -np $np "$BUILD/bench_bandwidth" 3 >"$OUT/bw$np.json" || exit 1
  cat "$OUT/bw$np.json"
done

echo "== sweep MLUPS on tests/bench/box.ini (320 x 256 x 192, periodic; the best of 3 runs)"
printf '%-12s %-7s %5s %10s %10s %8s %9s %9s\n' operator storage ranks "sweep" "step" "B/cell" roofline fraction
kernels=""
for op in bgk bgk-les trt mrt regularized; do
  # bgk-les: BGK with the Smagorinsky model (C = 0.15), as the paper's scenes run.
  les=0; [ $op = bgk-les ] && les=0.15
  for prec in double single; do
    bin="$BUILD/salto"; bytes=304
    [ $prec = single ] && bin="$BUILD/single/salto" && bytes=152
    for np in 1 2; do
      run="$OUT/box-$op-$prec-$np"
      sweep=0
      # Other tenants of the memory bus make single runs vary by a few %.
      for rep in 1 2 3; do
        $MPIRUN -np $np "$bin" tests/bench/box.ini output.dir="$run-$rep" collision.operator=${op%-les} \
          collision.smagorinsky=$les \
          >"$run.log" 2>&1 || { tail -3 "$run.log"; exit 1; }
        r="$run-$rep/summary.json"
        cells=$(field fluid_cells "$r"); steps=$(field steps "$r"); wall=$(field wall_seconds "$r")
        this=$(calc "$cells * $steps / ($(field sweeps_share "$r") * $wall) / 1e6")
        if awk "BEGIN { exit !($this > $sweep) }"; then
          sweep=$this; rm -rf "$run"; mv "$run-$rep" "$run"
        else
          rm -rf "$run-$rep"
        fi
      done
      s="$run/summary.json"
      step=$(calc "$(field mlups "$s")")
      bw=$(field inplace_roofline "$OUT/bw$np.json")
      roof=$(calc "$bw * 1e9 / $bytes / 1e6")
      frac=$(calc "$sweep / $roof")
      printf '%-12s %-7s %5d %10s %10s %8d %9s %9s\n' $op $prec $np "$sweep" "$step" $bytes "$roof" "$frac"
      kernels="$kernels{\"operator\": \"$op\", \"storage\": \"$prec\", \"ranks\": $np, \"sweep_mlups\": $sweep, \"step_mlups\": $step, \"bytes_per_update\": $bytes, \"roofline_mlups\": $roof, \"fraction\": $frac, \"bytes_per_cell\": $(field bytes_per_cell "$s")},"
    done
  done
done

echo "== the sweep against lbmpy's generated AA kernel (BGK, tests/bench/lbmpy.sh; interleaved, the best of 3)"
lbmpy_rows=""
if lb=$(tests/bench/lbmpy.sh); then
  printf '%-7s %5s %12s %12s %7s %9s\n' storage ranks "salto MLUPS" "lbmpy MLUPS" ratio roofline
  for prec in double single; do
    bin="$BUILD/salto"; bytes=304; lbb="$lb/bench_d"
    [ $prec = single ] && bin="$BUILD/single/salto" && bytes=152 && lbb="$lb/bench_f"
    for np in 1 2; do
      best_s=0; best_l=0
      for rep in 1 2 3; do
        l=$(OMP_NUM_THREADS=$np OMP_PROC_BIND=close "$lbb" lbmpy_aa 256 20 1 | sed -n 's/.*kernel_MLUPS median=\([0-9.]*\).*/\1/p')
        run="$OUT/side-$prec-$np"
        rm -rf "$run"
        $MPIRUN -np $np "$bin" tests/bench/box.ini output.dir="$run" collision.operator=bgk \
          >"$run.log" 2>&1 || { tail -3 "$run.log"; exit 1; }
        r="$run/summary.json"
        this=$(calc "$(field fluid_cells "$r") * $(field steps "$r") / ($(field sweeps_share "$r") * $(field wall_seconds "$r")) / 1e6")
        awk "BEGIN { exit !($this > $best_s) }" && best_s=$this
        awk "BEGIN { exit !(${l:-0} > $best_l) }" && best_l=$l
      done
      roof=$(calc "$(field inplace_roofline "$OUT/bw$np.json") * 1e9 / $bytes / 1e6")
      ratio=$(calc "$best_s / $best_l")
      printf '%-7s %5d %12s %12s %7s %9s\n' $prec $np "$best_s" "$best_l" "$ratio" "$roof"
      for k in "$best_s" "$best_l"; do
        awk "BEGIN { exit !($k > $roof) }" &&
          echo "  a kernel at $k MLUPS exceeds the probe's roofline of $roof: the probe is too weak"
      done
      lbmpy_rows="$lbmpy_rows{\"storage\": \"$prec\", \"ranks\": $np, \"salto_sweep_mlups\": $best_s, \"lbmpy_aa_mlups\": $best_l, \"ratio\": $ratio, \"roofline_mlups\": $roof},"
    done
  done
else
  echo "(skipped: no lbmpy harness)"
fi

echo "== features a scene does not have cost it nothing: the kernel box (no walls, grains or output), BGK float64, 2 ranks"
s="$OUT/box-bgk-double-2/summary.json"
absent=$(calc "$(field boundaries_share "$s") + $(field grains_share "$s") + $(field output_share "$s")")
printf 'boundaries %s, grains %s, output %s of the step: %s in all\n' "$(field boundaries_share "$s")" \
  "$(field grains_share "$s")" "$(field output_share "$s")" "$absent"

echo "== whole step of the paper scene (q0.84 with its grain in the flow and its snapshots, 2 ranks, 40 steps; the fastest of 3 runs)"
printf '%-6s %11s %11s %7s %7s %7s %7s %7s %7s %7s %7s\n' scene "MLUPS fluid" "MLUPS cells" sweeps bounds ghosts halo grains output checks "B/cell"
scenes=""
for res in d10 d30; do
  run="$OUT/paper-$res"
  scene=input/paper/q0.84-$res.ini
  dt=$(sed -n 's/^dt = \([0-9.]*\) us/\1/p' $scene)
  every=$(sed -n 's/^snapshot_interval = \([0-9.]*\) ms/\1/p' $scene)
  best=0
  # A step of d10 takes a few ms: the scheduler of a 2-core machine moves
  # single runs' halo wait by several % of it.
  for rep in 1 2 3; do
    rm -rf "$run-$rep"
    $MPIRUN -np 2 "$BUILD/salto" $scene output.dir="$run-$rep" output.fields=false \
      "time.duration=$(calc "40 * $dt") us" diagnostics.check_interval=40 grains.release_time=0 \
      >"$run.log" 2>&1 || { tail -3 "$run.log"; exit 1; }
    this=$(field mlups "$run-$rep/summary.json")
    if awk "BEGIN { exit !($this > $best) }"; then
      best=$this; rm -rf "$run"; mv "$run-$rep" "$run"
    else
      rm -rf "$run-$rep"
    fi
  done
  s="$run/summary.json"
  # One snapshot (the initial one) in 40 steps over-weighs it: the share at
  # the scene's own cadence is its cost over that of a cadence's steps.
  wall=$(field wall_seconds "$s")
  snap=$(calc "$(field snapshot_seconds "$s") / $(field snapshots_written "$s")")
  step=$(calc "$wall * (1 - $(field output_share "$s")) / 40")
  output=$(calc "($wall * $(field output_share "$s") - $snap) / $wall + $snap / ($snap + $every * 1000 / $dt * $step)")
  printf '%-6s %11s %11s %7s %7s %7s %7s %7s %7s %7s %7s\n' $res "$(calc "$(field mlups "$s")")" \
    "$(calc "$(field mlups_all_cells "$s")")" "$(calc "$(field sweeps_share "$s")")" \
    "$(calc "$(field boundaries_share "$s")")" "$(calc "$(field ghosts_share "$s")")" \
    "$(calc "$(field halo_wait_share "$s")")" "$(calc "$(field grains_share "$s")")" \
    "$output" "$(calc "$(field checks_share "$s")")" "$(calc "$(field bytes_per_cell "$s")")"
  scenes="$scenes{\"scene\": \"q0.84-$res\", \"ranks\": 2, \"mlups_fluid\": $(field mlups "$s"), \"mlups_cells\": $(field mlups_all_cells "$s"), \"sweeps_share\": $(field sweeps_share "$s"), \"boundaries_share\": $(field boundaries_share "$s"), \"ghosts_share\": $(field ghosts_share "$s"), \"halo_wait_share\": $(field halo_wait_share "$s"), \"grains_share\": $(field grains_share "$s"), \"output_share_at_cadence\": $output, \"snapshot_seconds\": $snap, \"checks_share\": $(field checks_share "$s"), \"bytes_per_cell\": $(field bytes_per_cell "$s")},"
done

echo "== the halo against the slab thickness: q0.84-d10 (134 planes), 40 steps on 2-4 ranks (3 and 4 oversubscribe the cores: their times show the exchange works, not what it costs)"
printf '%-6s %7s %12s %9s %10s\n' ranks planes "face bytes" "step ms" "halo wait"
halo_rows=""
scene=input/paper/q0.84-d10.ini
dt=$(sed -n 's/^dt = \([0-9.]*\) us/\1/p' $scene)
nx=$(sed -n 's/^cells_x = \([0-9]*\).*/\1/p' $scene); ny=$(sed -n 's/^cells_y = \([0-9]*\).*/\1/p' $scene); nz=$(sed -n 's/^cells_z = \([0-9]*\).*/\1/p' $scene)
for np in 2 3 4; do
  run="$OUT/halo-$np"
  rm -rf "$run"
  $MPIRUN -np $np "$BUILD/salto" $scene output.dir="$run" output.fields=false \
    "time.duration=$(calc "40 * $dt") us" diagnostics.check_interval=40 grains.release_time=0 \
    >"$run.log" 2>&1 || { tail -3 "$run.log"; exit 1; }
  s="$run/summary.json"
  face=$((5 * (ny + 2) * (nz + 2) * 8))
  step=$(calc "1e3 * $(field wall_seconds "$s") * (1 - $(field output_share "$s")) / 40")
  printf '%-6d %7s %12d %9s %10s\n' $np "$(calc "$nx / $np")" $face "$step" "$(calc "$(field halo_wait_share "$s")")"
  halo_rows="$halo_rows{\"ranks\": $np, \"planes\": $(calc "$nx / $np"), \"face_bytes\": $face, \"step_ms\": $step, \"halo_wait_share\": $(field halo_wait_share "$s")},"
done

echo "== snapshot write bandwidth (tests/bench/snapshots.sh)"
tests/bench/snapshots.sh || exit 1

echo "== the grain step alone, no fluid (tests/bench/grains.c): 1, 100 and 1000 grains over a bed in a periodic pipe, impulses, and 1000 with linear soft contacts, 400 steps"
"$BUILD/bench_grains" 400 >"$OUT/grains.json" || exit 1
cat "$OUT/grains.json"

echo "== the grains' part of a whole coupled step: the bed-load conduit (input/bedload/bedload-q0.58-d10.ini) with 1, 100 and, 10 times as long, 1000 grains falling onto the bed, 40 steps on 1 and 2 ranks"
printf '%-7s %5s %8s %8s %8s %10s %10s\n' grains ranks cells_x MLUPS grains "grain work" "root's work"
scene=input/bedload/bedload-q0.58-d10.ini
dt=$(sed -n 's/^dt = \([0-9.]*\) us/\1/p' $scene)
# The 100 grains of the scene; its first alone; ten copies of its layer end to end.
head -n 3 input/bedload/mobile_layer.csv >"$OUT/grains1.csv"
cp input/bedload/mobile_layer.csv "$OUT/grains100.csv"
python3 input/bedload/mobile_layer.py --copies 10 --out "$OUT/grains1000.csv" || exit 1
cost_rows=""
for n in 1 100 1000; do
  nx=120; [ $n = 1000 ] && nx=1200
  for np in 1 2; do
    run="$OUT/grain-cost-$n-$np"
    rm -rf "$run"
    $MPIRUN -np $np "$BUILD/salto" $scene output.dir="$run" output.fields=false grid.cells_x=$nx \
      grains.file="$OUT/grains$n.csv" "time.duration=$(calc "40 * $dt") us" diagnostics.check_interval=40 \
      output.checkpoint_interval=0 >"$run.log" 2>&1 || { tail -3 "$run.log"; exit 1; }
    s="$run/summary.json"
    printf '%-7d %5d %8d %8s %8s %10s %10s\n' $n $np $nx "$(calc "$(field mlups "$s")")" \
      "$(calc "$(field grains_share "$s")")" "$(calc "$(field grains_work_share "$s")")" \
      "$(calc "$(field grains_root_work_share "$s")")"
    cost_rows="$cost_rows{\"grains\": $n, \"ranks\": $np, \"cells_x\": $nx, \"mlups_fluid\": $(field mlups "$s"), \"grains_share\": $(field grains_share "$s"), \"grains_work_share\": $(field grains_work_share "$s"), \"grains_root_work_share\": $(field grains_root_work_share "$s"), \"sweeps_share\": $(field sweeps_share "$s"), \"halo_wait_share\": $(field halo_wait_share "$s")},"
  done
done

{
  printf '{\n  "bandwidth": [%s, %s],\n' "$(cat "$OUT/bw1.json")" "$(cat "$OUT/bw2.json")"
  printf '  "kernels": [%s],\n' "${kernels%,}"
  printf '  "against_lbmpy": [%s],\n' "${lbmpy_rows%,}"
  printf '  "absent_features_share": %s,\n' "$absent"
  printf '  "paper_scenes": [%s],\n' "${scenes%,}"
  printf '  "halo": [%s],\n' "${halo_rows%,}"
  printf '  "snapshot_write": %s,\n' "$(cat "$OUT/snapshots.json")"
  printf '  "grain_step": %s,\n' "$(cat "$OUT/grains.json")"
  printf '  "grain_cost": [%s]\n}\n' "${cost_rows%,}"
} >"$json.tmp" && mv "$json.tmp" "$json"
echo "wrote $json"
