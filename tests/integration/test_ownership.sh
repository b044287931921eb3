#!/usr/bin/env bash
# Grain ownership across slabs: each grain is integrated by the rank whose
# slab holds its centre and handed on when it crosses a face or the
# periodic seam (src/coupling.c, "ownership"). On 1, 2, 3 and 4 ranks:
#  - face:  two grains colliding on the face x = 12 (2 and 4 ranks);
#  - seam:  the same two colliding across the periodic seam;
#  - pile, pile-soft: a grain dropped onto two on the floor either side of
#           the face (impulses, linear springs);
#  - chain: four grains in a row on the floor, each 0.2 mm from the next,
#           across the faces at 12 and 18 on 4 ranks;
#  - slide: a grain sliding on the floor across that face with soft
#           contacts, its spring with the floor travelling with it;
#  - many, many-soft: 20 grains drifting across faces and the seam, settling
#           on the floor and on one another (impulses, linear springs), and
#           each through a checkpoint onto another rank count (2 to 3, 4 to 1);
#  - wide:  the 20 grains of many four times along a box four times as long
#           (once per slab of 4 ranks);
#  - hundred: the 20 grains of many five times along a box five times as
#           long, 100 grains;
# the state hash and the trajectories (contacts included) are bitwise those
# of 1 rank; the grains change owners; each contact cluster is stepped once,
# by the owner of its lowest-id grain, not by the root; a contact across a
# face or the seam is in the log once; the pile stands; the root does not
# keep the whole record; a restart refuses a trajectories.h5 that does not
# hold the record up to its checkpoint.
set -u
. "$(dirname "$0")/../lib.sh"

hash() { sed -n 's/.*"state_hash": "\([0-9a-f]*\)".*/\1/p' "$1/summary.json"; }
# The counts of the "grains owned per rank" line: owned, then integrated.
owned() { sed -n 's/^grains *owned per rank at the end: \([0-9 ]*\);.*/\1/p' "$1"; }
integrated() { sed -n 's/^grains .*grain steps integrated per rank: \([0-9 ]*\);.*/\1/p' "$1"; }
# The contact clusters of more than one grain each rank stepped.
clusters() { sed -n 's/^grains .*contact clusters stepped per rank: \([0-9 ]*\)$/\1/p' "$1"; }
sum() { local n=0 v; for v in $1; do n=$((n + v)); done; echo "$n"; }
collisions() { h5ls "$1/trajectories.h5/collisions/grain" | sed -n 's/.*{\([0-9]*\).*/\1/p'; }
# contacts of grain with grain (partner_kind 0) in the collision log
# The collision log, a line "time grain partner_kind partner" per contact.
contact_log() {
  local d
  for d in time grain partner_kind partner; do
    h5dump -d "/collisions/$d" -y -w 0 "$1/trajectories.h5" 2>/dev/null |
      awk '/^ *[-0-9]/ { gsub(",", " "); for (i = 1; i <= NF; ++i) print $i }' >"$1.$d"
  done
  paste -d ' ' "$1.time" "$1.grain" "$1.partner_kind" "$1.partner"
}
# Contacts in the log twice, and grain-grain ones without the partner's
# (each is logged from both grains): "TWICE UNPAIRED".
log_faults() {
  contact_log "$1" | awk '{ ++seen[$0] } $3 == 0 { pair[$1 " " $2 " " $4] = 1 }
    END { for (k in seen) if (seen[k] > 1) ++d
          for (k in pair) { split(k, f, " "); if (!((f[1] " " f[3] " " f[2]) in pair)) ++u }
          print d + 0, u + 0 }'
}
grain_contacts() { h5dump -d /collisions/partner_kind -y -w 0 "$1/trajectories.h5" 2>/dev/null |
  awk '/^ *[0-9]/ { gsub(",", " "); for (i = 1; i <= NF; ++i) if ($i == 0) ++n } END { print n + 0 }'; }

cases="face:ownership_face seam:ownership_face:grains.file=tests/scenes/ownership_seam.csv"
cases="$cases slide:ownership_slide many:ownership_many"
cases="$cases many-soft:ownership_many:grains.contact_model=linear"
cases="$cases pile:ownership_pile pile-soft:ownership_pile:grains.contact_model=linear"
cases="$cases chain:ownership_pile:grains.file=tests/scenes/ownership_chain.csv"
cases="$cases wide:ownership_many:grid.cells_x=96,grains.file=tests/scenes/ownership_wide.csv"
# hundred: the 20 grains of many five times along a box five times as long.
awk -F, 'NR == 1 { print; next } { for (k = 0; k < 5; ++k) { $1 += 0; printf "%g", $1 + 24 * k
  for (i = 2; i <= NF; ++i) printf ",%s", $i; print "" } }' tests/scenes/ownership_many.csv >"$WORK/hundred.csv"
cases="$cases hundred:ownership_many:grid.cells_x=120,grains.file=$WORK/hundred.csv"
for c in $cases; do
  IFS=: read -r name scene extra <<<"$c"
  for np in 1 2 3 4; do
    out="$WORK/$name-$np"
    # shellcheck disable=SC2086 # extra: key=value words (commas in $cases) or none
    if ! $SALTO_MPIRUN -np "$np" "$SALTO" "tests/scenes/$scene.ini" output.dir="$out" ${extra//,/ } \
      >"$out.log" 2>&1; then
      fail "$name on $np ranks: the run failed"; tail -3 "$out.log"; continue
    fi
    if [ "$np" = 1 ]; then
      ref=$(hash "$out")
      pass "$name on 1 rank (state hash $ref, $(collisions "$out") contacts)"
      continue
    fi
    if [ -n "$ref" ] && [ "$(hash "$out")" = "$ref" ] &&
      samerecord "$WORK/$name-1/trajectories.h5" "$out/trajectories.h5"; then
      pass "$name on $np ranks is bitwise identical to 1 rank"
    else
      fail "$name on $np ranks differs from 1 rank (hash $(hash "$out") vs $ref)"
    fi
  done
done

# A checkpoint amid it all: the soft scene stopped at step 150 on 2 ranks,
# its grains resting on the floor and on one another, continued on 3 to the
# end is bitwise the uninterrupted run (the springs gathered from their
# owners and handed out to the new ones).
out="$WORK/many-soft-2-3"
$SALTO_MPIRUN -np 2 "$SALTO" tests/scenes/ownership_many.ini output.dir="$out" \
  grains.contact_model=linear "time.duration=0.15 s" output.checkpoint_interval=150 >"$out.log" 2>&1
$SALTO_MPIRUN -np 3 "$SALTO" --restart "$out" "time.duration=0.3 s" >>"$out.log" 2>&1
[ -n "$(hash "$WORK/many-soft-1")" ] && [ "$(hash "$out")" = "$(hash "$WORK/many-soft-1")" ] &&
  samerecord "$WORK/many-soft-1/trajectories.h5" "$out/trajectories.h5" &&
  pass "many-soft: checkpoint on 2 ranks, continued on 3: bitwise the uninterrupted run" ||
  fail "many-soft: checkpoint on 2 ranks, continued on 3: $(hash "$out") vs $(hash "$WORK/many-soft-1")"

# The impulse scene stopped at step 150 on 4 ranks, continued on 1: the
# record kept in four parts is read back from trajectories.h5 by one rank.
out="$WORK/many-4-1"
$SALTO_MPIRUN -np 4 "$SALTO" tests/scenes/ownership_many.ini output.dir="$out" \
  "time.duration=0.15 s" output.checkpoint_interval=150 >"$out.log" 2>&1
cp -r "$out" "$WORK/stale" # the same checkpoint, for the refusals below
$SALTO_MPIRUN -np 1 "$SALTO" --restart "$out" "time.duration=0.3 s" >>"$out.log" 2>&1
[ -n "$(hash "$WORK/many-1")" ] && [ "$(hash "$out")" = "$(hash "$WORK/many-1")" ] &&
  samerecord "$WORK/many-1/trajectories.h5" "$out/trajectories.h5" &&
  pass "many: checkpoint on 4 ranks, continued on 1: bitwise the uninterrupted run" ||
  fail "many: checkpoint on 4 ranks, continued on 1: $(hash "$out") vs $(hash "$WORK/many-1")"

# A restart reads the record up to the checkpoint from trajectories.h5: one
# that holds less (an earlier run's, stopped at step 100) or none is refused
# with exit 2 naming it, and nothing in the folder is written.
$SALTO_MPIRUN -np 2 "$SALTO" tests/scenes/ownership_many.ini output.dir="$WORK/early" \
  "time.duration=0.1 s" >"$WORK/early.log" 2>&1
sums() { (cd "$1" && find . -type f | sort | xargs md5sum); }
refused_record() { # NAME PATTERN: the stale folder, its trajectories.h5 made so
  local before rc
  before=$(sums "$WORK/stale")
  $SALTO_MPIRUN --quiet -np 2 "$SALTO" --restart "$WORK/stale" "time.duration=0.3 s" \
    >"$WORK/$1.out" 2>"$WORK/$1.err"
  rc=$?
  if [ $rc = 2 ] && grep -Eq "$2" "$WORK/$1.err" && [ "$(sums "$WORK/stale")" = "$before" ]; then
    pass "$1: refused, nothing written: $(grep -E "$2" "$WORK/$1.err")"
  else
    fail "$1: exit $rc"; cat "$WORK/$1.err"
  fi
}
cp "$WORK/early/trajectories.h5" "$WORK/stale/trajectories.h5"
refused_record "an earlier record" "stale/trajectories.h5: it holds 26 samples and [0-9]+ collisions, fewer than the 39"
rm "$WORK/stale/trajectories.h5"
refused_record "no record" "stale/trajectories.h5: cannot open"

# The owners keep the record: on 4 ranks the root keeps less than half of
# what one rank keeping every grain's does.
kept() { sed -n 's/^trajectory  record kept per rank at the end (kB): \([0-9. ]*\)$/\1/p' "$1"; }
read -r -a kb <<<"$(kept "$WORK/many-4.log")"
whole=$(kept "$WORK/many-1.log")
[ "${#kb[@]}" = 4 ] && [ -n "$whole" ] && awk -v r="${kb[0]}" -v w="$whole" 'BEGIN { exit !(2 * r < w) }' &&
  pass "many on 4 ranks: the record kept per rank ${kb[*]} kB, on 1 rank $whole kB" ||
  fail "many on 4 ranks: the root keeps ${kb[0]:-?} kB of the record, 1 rank ${whole:-?} kB"

# The collision on the face happened (a contact of grain with grain).
[ "$(grain_contacts "$WORK/face-1")" -ge 1 ] 2>/dev/null &&
  pass "face: the grains collided ($(grain_contacts "$WORK/face-1") grain-grain contacts)" ||
  fail "face: the grains never collided"

# A contact between grains owned by two ranks, across the face or the seam,
# is resolved once: no contact is in the log twice, each grain-grain one is
# there from both grains, and there are as many as on 1 rank.
for c in face-2 face-4 seam-2 seam-3 seam-4; do
  faults=$(log_faults "$WORK/$c") n=$(grain_contacts "$WORK/$c")
  [ "$faults" = "0 0" ] && [ "$n" -ge 1 ] && [ "$n" = "$(grain_contacts "$WORK/${c%-*}-1")" ] &&
    pass "$c: each grain-grain contact in the log once from each grain ($n)" ||
    fail "$c: $n grain-grain contacts, twice or unpaired: ${faults:-none}"
done

# A cluster is a connected component: the chain's four grains, of which only
# neighbours may touch, are one cluster in each of the 100 updates.
[ "$(clusters "$WORK/chain-1.log")" = 100 ] && [ "$(integrated "$WORK/chain-1.log")" = 400 ] &&
  pass "chain: one cluster of the four grains in each update" ||
  fail "chain: $(clusters "$WORK/chain-1.log") clusters, $(integrated "$WORK/chain-1.log") steps"

# Each contact cluster is stepped once, by the owner of its lowest-id
# grain: the seam's by the last rank (grain 1 starts at x = 21.6 mm), the
# pile's on 3 and 4 ranks and the chain's on 4 by rank 1 (grain 1 at 9.9
# and 6.5 mm), none by the root.
for c in seam-2 seam-3 seam-4 pile-3 pile-4 chain-4; do
  read -r -a k <<<"$(clusters "$WORK/$c.log")"
  np=${c##*-} total=$(clusters "$WORK/${c%-*}-1.log")
  if [ "${c%-*}" = seam ]; then at=$((np - 1)); else at=1; fi
  [ "${#k[@]}" = "$np" ] && [ "$total" -gt 0 ] 2>/dev/null && [ "${k[0]}" = 0 ] &&
    [ "${k[$at]}" = "$total" ] &&
    pass "$c: the $total contact clusters stepped on rank $at (per rank: ${k[*]})" ||
    fail "$c: contact clusters per rank ${k[*]:-none}, expected all $total on rank $at"
done
# The many grains' clusters: as many as on 1 rank, some stepped off the root.
for c in many-2 many-3 many-4 many-soft-3 many-soft-4; do
  per=$(clusters "$WORK/$c.log") total=$(clusters "$WORK/${c%-*}-1.log")
  [ -n "$per" ] && [ "$(sum "$per")" = "$total" ] && [ "$(sum "${per#* }")" -gt 0 ] &&
    pass "$c: $total contact clusters, stepped once each (per rank: $per)" ||
    fail "$c: contact clusters per rank '$per', $total on 1 rank"
done

# The pile stands: the top grain, dropped from 5.6 mm, ends above 5.3 mm,
# resting on the two below (their centres less than 4.5 mm apart; between
# them on the floor it would be at 2 mm). With springs each of its 6
# contacts (two with the floor, two grain-grain seen from both) began once on
# 4 ranks, where the top grain's owner (rank 2) is not the cluster's.
for c in pile-1 pile-soft-1; do
  z=$(h5dump -d /position -y -w 0 "$WORK/$c/trajectories.h5" 2>/dev/null |
    awk '/^ *[-0-9]/ { gsub(",", " "); z = $NF } END { print z * 1e3 }')
  awk -v z="$z" 'BEGIN { exit !(z > 5.3) }' &&
    pass "$c: the top grain rests on the two (z = $z mm)" ||
    fail "$c: the top grain fell to z = ${z:-none} mm"
done
began=$(contact_log "$WORK/pile-soft-4" | awk '{ print $2, $3, $4 }' | sort | uniq | wc -l)
[ "$(collisions "$WORK/pile-soft-4")" = 6 ] && [ "$began" = 6 ] &&
  pass "pile-soft on 4 ranks: each of the 6 contacts began once (springs kept across ranks)" ||
  fail "pile-soft on 4 ranks: $(collisions "$WORK/pile-soft-4") contacts began, $began distinct"

# The sliding grain's contact with the floor began once: its spring was not
# lost when the grain changed owner (from rank 0 to rank 1 on 2 ranks).
[ "$(owned "$WORK/slide-2.log")" = "0 1" ] && [ "$(collisions "$WORK/slide-2")" = 1 ] &&
  pass "slide: the grain changed owner in one lasting contact with the floor" ||
  fail "slide: owners at the end '$(owned "$WORK/slide-2.log")', $(collisions "$WORK/slide-2") contacts began"

# The many grains changed owners: on 2 ranks 12 start in rank 0's slab
# (x < 12), and the seam is crossed (a sampled x jumps by more than half the
# box, 24 mm).
now=$(owned "$WORK/many-2.log")
[ -n "$now" ] && [ "$now" != "12 8" ] &&
  pass "many: owners changed ($now at the end, 12 8 at the start)" ||
  fail "many: the grains kept their owners ('$now' at the end)"
jumps=$(h5dump -d /position -y -w 0 "$WORK/many-1/trajectories.h5" 2>/dev/null | awk '
  /^ *[-0-9]/ { gsub(",", " "); for (i = 1; i <= NF; i += 3) x[n++] = $i }
  END { g = 20; for (k = g; k < n; ++k) { d = x[k] - x[k - g]; if (d > 0.012 || d < -0.012) ++j } print j + 0 }')
[ "$jumps" -gt 0 ] 2>/dev/null && pass "many: grains crossed the periodic seam ($jumps times)" ||
  fail "many: no grain crossed the periodic seam"

# The root integrates its share: wide on 4 ranks is many once per slab
# (grain steps a quarter each, where stepping every cluster on the root
# gave it 4254 of 12000).
read -r -a steps <<<"$(integrated "$WORK/wide-4.log")"
total=$(sum "$(integrated "$WORK/wide-1.log")")
[ "${#steps[@]}" = 4 ] && [ "$total" -gt 0 ] && [ $((4 * steps[0])) -le "$total" ] &&
  pass "wide on 4 ranks: the root integrated ${steps[0]} of $total grain steps (${steps[*]})" ||
  fail "wide on 4 ranks: the root integrated ${steps[0]:-none} of $total grain steps"

# Each rank integrates its own grains: on 4 ranks the root's share is not all.
read -r -a steps <<<"$(integrated "$WORK/many-4.log")"
total=$(( ${steps[0]:-0} + ${steps[1]:-0} + ${steps[2]:-0} + ${steps[3]:-0} ))
[ "${#steps[@]}" = 4 ] && [ "${steps[0]}" -lt "$total" ] && [ "${steps[1]}" -gt 0 ] &&
  pass "many on 4 ranks: grain steps integrated per rank ${steps[*]}" ||
  fail "many on 4 ranks: the root integrated every grain (${steps[*]:-none})"
finish
