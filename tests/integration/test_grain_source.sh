#!/usr/bin/env bash
# The grain source (grains.source_rate, docs/grains.md "Bed load"),
# tests/scenes/grain_source.ini: 12 grains due every 10 ms from 10 ms.
#  - held still (grains.gravity = 0, the fluid at rest), every grain stays where
#    it was released, so which releases go, when and where is known in
#    advance: the places drawn again here from the seed (GSL's MT19937 is
#    numpy's with legacy seeding), a grain released at the first update from
#    its due time at which its place of the moment (the next of its 8 each
#    grains.source_patience, by default one release interval) is clear of the
#    grains released before it by the contact distance, never otherwise; some
#    released at a later place, some never (summary.json's source block and
#    the closing source line count them); no collision;
#  - falling (the scene's gravity): the trajectories bitwise the same on 1, 2,
#    3 and 4 ranks (slab faces and the seam among the release places) and
#    across a checkpoint taken while releases wait, on 2 ranks continued on 3;
#    every grain released at or after its due time (a release falls on an
#    update, and so on a sample: both every step pair), some past the
#    patience, and at that sample clear of every other grain by the contact
#    distance.
set -u
. "$(dirname "$0")/../lib.sh"
SCENE=tests/scenes/grain_source.ini
PY=build/venv/bin/python

run still 2 "$SCENE" grains.gravity=0 output.dir="$WORK/still"
if [ "$rc" != 0 ]; then
  fail "still: exit status $rc"; cat "$WORK/still.err"
elif msg=$("$PY" - "$WORK/still/trajectories.h5" "$WORK/still/summary.json" "$WORK/still.out" \
    2>&1 <<'PY'
import json
import sys
import h5py
import numpy as np
# The scene's region (mm = cells here), radius, gap, period along x, steps
# (1 ms; the grains move every step pair, for 0.2 s), times and seed; the
# patience is the default, one release interval (10 steps).
lo, hi = np.array([0.0, 4.0, 6.0]), np.array([24.0, 12.0, 12.0])
reach, period, patience, places_per_grain = 2 * 2.0 + 0.5, 24.0, 10, 8
due = 10 + 10 * np.arange(12)
gen = np.random.MT19937(0)
gen._legacy_seeding(7)
draw = lo + (hi - lo) * (gen.random_raw(36 * places_per_grain) / 2.0**32).reshape(-1, 3)
# Each grain's first place, then the rest of its places after every grain's first.
places = np.concatenate([draw[:12, None], draw[12:].reshape(12, places_per_grain - 1, 3)], axis=1)
def apart(p, q):
    d = p - q
    d[0] -= period * np.round(d[0] / period)
    return np.linalg.norm(d) >= reach
released = {}
for step in range(0, 201, 2):
    for k in range(12):
        if k in released or step < due[k]:
            continue
        p = places[k, (step - due[k]) // patience % places_per_grain]
        if all(apart(p, q) for _, q in released.values()):
            released[k] = (step, p)
with h5py.File(sys.argv[1], "r") as f:
    t, x = f["time"][()], f["position"][()] * 1e3
    ncol = len(f["collisions/time"])
for k in range(12):
    seen = np.flatnonzero(np.isfinite(x[:, k, 0]))
    if (k in released) != (seen.size > 0):
        sys.exit(f"grain {k + 1}: {'not ' if k in released else ''}released")
    if k in released:
        step, p = released[k]
        if abs(t[seen[0]] - 1e-3 * step) > 1e-9 or np.max(np.abs(x[seen[0], k] - p)) > 1e-9:
            sys.exit(f"grain {k + 1}: released at {t[seen[0]]} s at {x[seen[0], k]} mm, "
                     f"expected {1e-3 * step} s at {p} mm")
moved = sum(step >= due[k] + patience for k, (step, _) in released.items())
late = sum(step > due[k] for k, (step, _) in released.items())
if ncol or moved == 0 or len(released) == 12:
    sys.exit(f"{ncol} collisions, {len(released)} of 12 released, {moved} at a later place: "
             "expected no collision, some released at a later place and some never")
source = json.load(open(sys.argv[2]))["source"]
line = f"source      {len(released)} of 12 grains released; {12 - len(released)} due and waiting"
if source != {"grains": 12, "released": len(released), "waiting": 12 - len(released)} or \
        line not in open(sys.argv[3]).read():
    sys.exit(f"summary.json's source block {source} or the closing lines do not say {line}")
print(f"{len(released)} of 12 released at their times and places, {late} held back, {moved} of "
      f"them at a later place, the rest held and said so")
PY
); then
  pass "still: $msg"
else
  fail "still: $msg"
fi

same=1
for np in 1 2 3 4; do
  run "falling-$np" "$np" "$SCENE" time.duration=0.4 output.dir="$WORK/falling-$np"
  if [ "$rc" != 0 ]; then
    fail "falling on $np ranks: exit status $rc"; cat "$WORK/falling-$np.err"; same=0
  elif [ "$np" != 1 ] && ! samerecord "$WORK/falling-1/trajectories.h5" \
      "$WORK/falling-$np/trajectories.h5"; then
    fail "falling: the trajectories on $np ranks differ from 1 rank's"; same=0
  fi
done
[ "$same" = 1 ] && pass "falling: the trajectories bitwise the same on 1, 2, 3 and 4 ranks"

# Stopped at 0.2 s on 2 ranks, with grains due and held back, continued on 3.
out="$WORK/falling-2-3"
run split-first 2 "$SCENE" "time.duration=0.2 s" output.checkpoint_interval=200 output.dir="$out"
[ "$rc" = 0 ] && run split-rest 3 --restart "$out" "time.duration=0.4 s"
if [ "$rc" = 0 ] && samerecord "$WORK/falling-1/trajectories.h5" "$out/trajectories.h5"; then
  pass "falling: stopped at 0.2 s on 2 ranks, continued on 3: bitwise the uninterrupted run"
else
  fail "falling: stopped and continued: exit status $rc or trajectories that differ"
  cat "$WORK/split-first.err" "$WORK/split-rest.err" 2>/dev/null
fi

if [ "$same" = 1 ] && msg=$("$PY" - "$WORK/falling-2/trajectories.h5" 2>&1 <<'PY'
import sys
import h5py
import numpy as np
reach, due, period, patience = 2 * 2.0 + 0.5, 0.01 + 0.01 * np.arange(12), 24.0, 0.01
with h5py.File(sys.argv[1], "r") as f:
    t, x, ncol = f["time"][()], f["position"][()] * 1e3, len(f["collisions/time"])
held = moved = 0
for k in range(12):
    seen = np.flatnonzero(np.isfinite(x[:, k, 0]))
    if seen.size == 0:
        continue
    first = seen[0]
    held += t[first] > due[k] + 1e-9
    moved += t[first] >= due[k] + patience - 1e-9
    if t[first] < due[k] - 1e-9:
        sys.exit(f"grain {k + 1}: released at {t[first]} s, before its time {due[k]} s")
    d = x[first] - x[first, k]
    d[:, 0] -= period * np.round(d[:, 0] / period)
    gap = np.linalg.norm(d, axis=1)
    gap[k] = np.inf
    if np.nanmin(gap) < reach * (1 - 1e-12):
        sys.exit(f"grain {k + 1}: released {np.nanmin(gap):.4f} mm from another grain's "
                 f"centre, under the contact distance {reach} mm")
if ncol == 0 or moved == 0:
    sys.exit(f"{ncol} collisions, {held} releases held back, {moved} past the patience: the "
             "check saw no collision or no grain moved on to a later place")
print(f"every release clear by the contact distance, {held} held back ({moved} past the "
      f"patience), {ncol} collisions")
PY
); then
  pass "falling: $msg"
elif [ "$same" = 1 ]; then
  fail "falling: $msg"
fi
finish
