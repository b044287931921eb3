#!/usr/bin/env bash
# Parameter sweeps: one salto run for every combination of the values that a
# sweep file lists, each in its own folder with its resolved scene, submitted
# as one Slurm job array or run here a few at a time. Finished runs are
# skipped, checkpointed and interrupted ones continued, failed ones reported
# with their log while the others go on. The sweep file's format is in
# jobs/README.md; in short:
#   scene = input/paper/q{q}-d{d}.ini   the base scene; {name}: a run's value of an axis
#   q = 0.58 0.66                       an axis that sets no key (a variable)
#   collision.operator = bgk mrt        an axis of a scene key; one value: a fixed override
#   report = q d conduit.*              the columns of the report (each such line adds)
#   [resolution]                        an axis of named variants, keys set together:
#   coarse = grid.cells_x=64 "grid.dx=1 mm"
#
# Usage (from anywhere; paths in the sweep file are from the salto folder):
#   jobs/sweep.sh SWEEP [options] [-- SBATCH_OPTION ...]   submit the runs to do as one job array
#   jobs/sweep.sh SWEEP --local N [options]                run them here, N at a time
#   jobs/sweep.sh status SWEEP|DIR [--out DIR]             the state of every run
#   jobs/sweep.sh report SWEEP|DIR [--out DIR] [--columns LIST]
#                                  every run's summary.json in DIR/summary.csv and DIR/summary.md
#
# Options:
#   --out DIR        the sweep folder (default output/sweeps/NAME for a sweep file NAME.sweep)
#   --local N        run here, N runs at a time, each on plain $MPIRUN (default mpirun, with
#                    Open MPI's --oversubscribe, and --allow-run-as-root as root)
#   --ranks R        MPI ranks per run (here: default 2; under Slurm: --ntasks, default 4)
#   --dry-run        check the sweep, print its runs and the sbatch line; write nothing
#   --retry-failed   run the failed runs again too (from their checkpoint if they have one)
#   --columns LIST   report: these columns (comma-separated; patterns like saltation.*)
#                    instead of the sweep file's report line
#   -h, --help
#   After --, options for sbatch (--time=04:00:00 --partition=...); the continuations that a
#   run submits at its time limit get them too.
#
# Every run of the sweep is checked first (salto --check, which also resolves its scene): an
# unknown key or a bad value stops the sweep before any folder is made, with the sweep file's
# line. The sweep folder holds runs.tsv (each run's name and axis values; a row's number from 0
# is its array index), report (the report's columns), sweep (a copy of the sweep file) and
# runs/NAME/ for every run: scene.ini, log, exit, summary.json, fields.h5, checkpoint.h5.
# A run folder that exists keeps its scene; if the sweep now resolves it to another, the sweep
# stops: move that folder away to run it anew.
# A run's state: finished (summary.json says so), running (its task is alive), failed (salto
# exited with an error: 1 system, 2 bad input, 3 unstable), checkpointed (it has a checkpoint to
# continue from), pending. Exit status: 0 all done, 1 some runs failed, 2 bad sweep or usage,
# 4 the local sweep was stopped (TERM, INT): run it again to continue.
set -uo pipefail

die() { echo "sweep.sh: $*" >&2; wait; exit 2; } # wait: for the checks under way
usage() { sed -n '2,/^set -uo/p' "$0" | sed '$d; s/^# \{0,1\}//'; }
root=$(cd "$(dirname "$0")/.." && pwd)

cmd=sweep
case ${1:-} in status | report) cmd=$1 && shift ;; esac
arg='' out='' nlocal='' ranks='' dry=0 retry=0 columns='' sbatch_opts=()
while [ $# -gt 0 ]; do
  opt=$1
  case $opt in
    --) shift && sbatch_opts=("$@") && break ;;
    --*=*) val=${opt#*=} opt=${opt%%=*} ;;
    --out | --local | --ranks | --columns) [ $# -ge 2 ] || die "$opt needs a value"; val=$2 && shift ;;
  esac
  shift
  case $opt in
    --out) out=$val ;;
    --local) nlocal=$val ;;
    --ranks) ranks=$val ;;
    --columns) columns=$val ;;
    --dry-run) dry=1 ;;
    --retry-failed) retry=1 ;;
    -h | --help) usage && exit 0 ;;
    -*) die "unknown option '$opt' (see --help)" ;;
    *) [ -z "$arg" ] || die "one sweep file, not '$arg' and '$opt'"; arg=$opt ;;
  esac
done
[ -n "$arg" ] || { usage >&2; exit 2; }
[ -z "$nlocal" ] || [[ $nlocal =~ ^[1-9][0-9]*$ ]] || die "--local: '$nlocal' is not a whole number >= 1"
[ -z "$ranks" ] || [[ $ranks =~ ^[1-9][0-9]*$ ]] || die "--ranks: '$ranks' is not a whole number >= 1"
[ -z "$nlocal" ] || [ $dry = 0 ] || die "--dry-run prints the sbatch line: not with --local"
abspath() { case $1 in /*) echo "$1" ;; *) echo "$PWD/$1" ;; esac; }

sweep='' sweep_path=''
if [ -d "$arg" ] && [ "$cmd" != sweep ]; then
  out=${out:-$arg}
elif [ -f "$arg" ]; then
  sweep=$arg sweep_path=$(abspath "$arg") # the name as given, for messages
  base=$(basename "$arg") && base=${base%.*}
  out=${out:-$root/output/sweeps/$base}
else
  die "cannot read the sweep file $arg"
fi
out=$(abspath "$out")
SALTO=$(abspath "${SALTO:-$root/build/salto}")
export SALTO
cd "$root" || exit 1 # scenes name their files from the salto folder

# ---- the sweep file -------------------------------------------------------
# The axes in file order: name, kind (key: a scene key; var: a variable;
# variants: named sets of keys), the line that made it and its number of values.
ax_name=() ax_kind=() ax_line=() ax_n=()
declare -A ax_val ax_set ax_at # [axis,j]: value or variant label; a variant's keys, one a line; its line
scene_tmpl='' scene_line=0 report_cols=''
tmp=$(mktemp -d "${TMPDIR:-/tmp}/sweep.XXXXXX")
trap 'rm -rf "$tmp"' EXIT

trim() { local s=${1#"${1%%[![:space:]]*}"}; printf '%s' "${s%"${s##*[![:space:]]}"}"; }

words() { # LINE TEXT: TEXT's blank-separated words (quotes group) into $words
  words=()
  [ -n "$2" ] || return 0
  printf '%s' "$2" | xargs printf '%s\0' >"$tmp/words" 2>/dev/null || die "$sweep:$1: unmatched quote"
  mapfile -d '' words <"$tmp/words"
}

new_axis() { # NAME KIND LINE
  local a
  for a in "${!ax_name[@]}"; do
    [ "${ax_name[a]}" != "$1" ] || die "$sweep:$3: $1: given twice (first at line ${ax_line[a]})"
  done
  ax_name+=("$1") ax_kind+=("$2") ax_line+=("$3") ax_n+=(0)
}

add_value() { # VALUE LINE [KEYS]: a value of the last axis
  local a=$((${#ax_name[@]} - 1))
  local j=${ax_n[a]}
  ax_val[$a,$j]=$1 ax_at[$a,$j]=$2 ax_set[$a,$j]=${3:-}
  ax_n[a]=$((j + 1))
}

parse_sweep() {
  local n=0 raw line name rest section='' w keys j a=0
  while IFS= read -r raw || [ -n "$raw" ]; do
    n=$((n + 1))
    line=${raw%%[[:space:]]#*}
    [[ $line != \#* ]] || line=''
    line=$(trim "$line")
    [ -n "$line" ] || continue
    if [[ $line =~ ^\[[[:space:]]*([A-Za-z_][A-Za-z0-9_]*)[[:space:]]*\]$ ]]; then
      section=${BASH_REMATCH[1]}
      case $section in scene | report | run) die "$sweep:$n: [$section]: a reserved name" ;; esac
      new_axis "$section" variants $n
      continue
    fi
    [[ $line == *=* ]] || die "$sweep:$n: '$line': expected 'name = values', '[axis]' or, in an axis, 'label = key=value ...'"
    name=$(trim "${line%%=*}") rest=$(trim "${line#*=}")
    words $n "$rest"
    if [ -n "$section" ]; then
      [[ $name =~ ^[A-Za-z0-9._+-]+$ ]] || die "$sweep:$n: '$name': a variant's label is letters, digits and . _ + -"
      a=$((${#ax_name[@]} - 1))
      for ((j = 0; j < ax_n[a]; j++)); do
        [ "${ax_val[$a,$j]}" != "$name" ] || die "$sweep:$n: [$section] $name: given twice (first at line ${ax_at[$a,$j]})"
      done
      keys=''
      for w in ${words[@]+"${words[@]}"}; do
        [[ $w =~ ^([a-z0-9_]+\.[a-z0-9_]+|scene)= ]] ||
          die "$sweep:$n: [$section] $name: '$w': expected section.key=value or scene=FILE (an axis of one key is a line 'section.key = v1 v2' above the first [axis])"
        keys+=$w$'\n'
      done
      add_value "$name" $n "$keys"
      continue
    fi
    [ ${#words[@]} -gt 0 ] || die "$sweep:$n: $name: no value"
    case $name in
      scene)
        [ ${#words[@]} = 1 ] || die "$sweep:$n: scene: one file (several: a variable in its name, scene = q{q}.ini)"
        [ -z "$scene_tmpl" ] || die "$sweep:$n: scene: given twice (first at line $scene_line)"
        scene_tmpl=${words[0]} scene_line=$n
        continue
        ;;
      report) report_cols+="${report_cols:+ }${words[*]}" && continue ;;
      run) die "$sweep:$n: run: a reserved name" ;;
      *.*) [[ $name =~ ^[a-z0-9_]+\.[a-z0-9_]+$ ]] || die "$sweep:$n: '$name': not a section.key" && new_axis "$name" key $n ;;
      *) [[ $name =~ ^[A-Za-z_][A-Za-z0-9_]*$ ]] || die "$sweep:$n: '$name': a variable's name is a letter or _, then letters, digits, _" && new_axis "$name" var $n ;;
    esac
    for w in "${words[@]}"; do add_value "$w" $n; done
  done <"$sweep_path"
  [ -n "$scene_tmpl" ] || die "$sweep: no 'scene = FILE' line"
  for a in "${!ax_name[@]}"; do
    [ "${ax_n[a]}" -gt 0 ] || die "$sweep:${ax_line[a]}: [${ax_name[a]}]: no variants"
  done
}

# ---- the runs -------------------------------------------------------------
# Combination C: the first axis varies slowest.
sel=()
select_run() {
  local c=$1 a
  for ((a = ${#ax_name[@]} - 1; a >= 0; a--)); do
    sel[a]=$((c % ax_n[a])) c=$((c / ax_n[a]))
  done
}

subst() { # LINE TEXT: TEXT with every {name} the selected value of axis name, in $subst
  local s=$2 a
  for a in "${!ax_name[@]}"; do s=${s//"{${ax_name[a]}}"/"${ax_val[$a,${sel[a]}]}"}; done
  [[ ! $s =~ \{[A-Za-z_][A-Za-z0-9_.]*\} ]] || die "$sweep:$1: ${BASH_REMATCH[0]} names no axis"
  subst=$s
}

# Run C: its scene (and the line that chose it), overrides with their lines, and name.
build_run() {
  select_run "$1"
  local a j at w parts=() v
  subst $scene_line "$scene_tmpl"
  scene=$subst scene_at=$scene_line ovr=() ovr_at=()
  for a in "${!ax_name[@]}"; do
    j=${sel[a]} at=${ax_at[$a,${sel[a]}]} v=${ax_val[$a,${sel[a]}]}
    case ${ax_kind[a]} in
      key)
        subst "$at" "$v"
        v=$subst ovr+=("${ax_name[a]}=$v") ovr_at+=("$at")
        ;;
      variants)
        while IFS= read -r w; do
          [ -n "$w" ] || continue
          subst "$at" "$w"
          if [[ $subst == scene=* ]]; then
            scene=${subst#scene=} scene_at=$at
          else
            ovr+=("$subst") ovr_at+=("$at")
          fi
        done <<<"${ax_set[$a,$j]}"
        ;;
    esac
    [ "${ax_n[a]}" -gt 1 ] || continue
    case ${ax_kind[a]} in
      key) v=${ax_name[a]##*.}$v ;;
      var) v=${ax_name[a]}$v ;;
    esac
    parts+=("${v//[^A-Za-z0-9._+-]/_}")
  done
  name=$(IFS=- && echo "${parts[*]}")
  name=${name:-run}
}

# Checks every run with salto --check into $tmp/C.ini, side by side (each
# check is mostly MPI's start-up, which Open MPI halves for a singleton that
# spawns no daemon); fills names[] and runs[] (scene and overrides) and stops
# at the first bad run, naming the sweep file's line.
names=() runs=()
check_runs() {
  local c i at msg key total=1 a ncpu
  declare -A seen
  ncpu=$(nproc 2>/dev/null || echo 2)
  for a in "${!ax_name[@]}"; do total=$((total * ax_n[a])); done
  for ((c = 0; c < total; c++)); do
    build_run $c
    [ -z "${seen[$name]:-}" ] ||
      die "$sweep: runs $((seen[$name] - 1)) and $c would share the folder $name: name the values apart (a variable or a variant's label)"
    seen[$name]=$((c + 1)) names+=("$name") runs+=("$scene${ovr[*]+ ${ovr[*]@Q}}")
    while [ "$(jobs -rp | wc -l)" -ge "$ncpu" ]; do wait -n; done
    # The run folders are the sweep's own: a run started again replaces what
    # an interrupted start left there (output.overwrite).
    { OMPI_MCA_ess_singleton_isolated=1 "$SALTO" --check "$scene" ${ovr[@]+"${ovr[@]}"} output.dir="$out/runs/$name" output.overwrite=true >"$tmp/$c.ini" 2>"$tmp/$c.err"
      echo $? >"$tmp/$c.rc"; } &
  done
  wait
  for ((c = 0; c < total; c++)); do
    [ "$(cat "$tmp/$c.rc")" != 0 ] || continue
    build_run $c
    msg=$(grep -m1 . "$tmp/$c.err")
    at=$scene_at
    if [[ $msg =~ ^command\ line:\ ([a-z0-9_]+\.[a-z0-9_]+): ]]; then
      key=${BASH_REMATCH[1]} msg=${msg#command line: }
      for i in "${!ovr[@]}"; do [[ ${ovr[i]} != "$key="* ]] || at=${ovr_at[i]}; done
    fi
    die "$sweep:$at: $msg (run $name)"
  done
}

# Refuses a run folder whose scene is not the one the sweep gives it now
# (comments aside: a run rewrites its scene.ini, naming another source).
compare_existing() {
  local c d
  for c in "${!names[@]}"; do
    d=$out/runs/${names[c]}
    if [ -f "$d/scene.ini" ] && ! cmp -s <(grep -v '^#' "$d/scene.ini") <(grep -v '^#' "$tmp/$c.ini"); then
      die "$d/scene.ini is not the scene that $sweep gives it now (did the sweep change?): move the folder away to run it anew"
    fi
  done
}

atomic() { cat >"$1.tmp" && mv "$1.tmp" "$1"; } # FILE: stdin into FILE, whole or not at all

# Writes the run folders that are new and the sweep's own files.
prepare() {
  local c d a
  mkdir -p "$out/runs" || die "cannot make $out/runs"
  for c in "${!names[@]}"; do
    d=$out/runs/${names[c]}
    [ -f "$d/scene.ini" ] && continue
    mkdir -p "$d" && atomic "$d/scene.ini" <"$tmp/$c.ini" || die "cannot write $d/scene.ini"
  done
  {
    printf 'run'
    for a in "${!ax_name[@]}"; do [ "${ax_n[a]}" -le 1 ] || printf '\t%s' "${ax_name[a]}"; done
    echo
    for c in "${!names[@]}"; do
      select_run "$c"
      printf '%s' "${names[c]}"
      for a in "${!ax_name[@]}"; do [ "${ax_n[a]}" -le 1 ] || printf '\t%s' "${ax_val[$a,${sel[a]}]}"; done
      echo
    done
  } | atomic "$out/runs.tsv" || die "cannot write $out/runs.tsv"
  echo "$report_cols" | atomic "$out/report" && atomic "$out/sweep" <"$sweep_path" || die "cannot write in $out"
}

# ---- states ---------------------------------------------------------------
live() { # HOST PID JOB: whether that task still runs (or is queued)
  if [ -n "$3" ] && command -v squeue >/dev/null 2>&1; then
    [ -n "$(squeue -h -j "$3" 2>/dev/null)" ]
  else
    [ "$1" = "$(hostname)" ] && grep -qs sweep.sbatch "/proc/$2/cmdline"
  fi
}

# Sets state and detail of run folder DIR.
state_of() {
  local d=$1 rc host pid job msg
  state=pending detail=''
  if grep -qs '"status": "finished"' "$d/summary.json"; then
    state=finished detail="$(sed -n 's/^  "steps": \([0-9]*\),/\1/p' "$d/summary.json") steps"
  elif [ -f "$d/running" ] && read -r host pid job <"$d/running" && live "$host" "$pid" "${job:-}"; then
    state=running detail="on $host${job:+ (job $job)}"
    [ "$host" != queued ] || detail="queued (job $job)"
  elif [ -f "$d/exit" ] && read -r rc <"$d/exit" && [ "$rc" != 0 ] && [ "$rc" != 4 ]; then
    case $rc in 1) msg="system error" ;; 2) msg="bad input" ;; 3) msg="unstable" ;; *) msg="not salto's: mpirun's, or a signal" ;; esac
    state=failed detail="exit $rc ($msg): $(salto_message "$d")"
  elif [ -f "$d/checkpoint.h5" ]; then
    state=checkpointed detail="continues from its checkpoint"
  fi
}

# A run's log without mpirun's report of a failed job.
salto_log() {
  grep -v -e '^-\{5,\}' -e 'mpirun\|Primary job\|Process name\|Exit code\|process returned\|the job to be\|job has been aborted\|^ *$' \
    "$1/log" 2>/dev/null
}

# The last line of a failed run's log that is salto's.
salto_message() { salto_log "$1" | grep -v '^===' | tail -1; }

read_runs() { # the sweep folder's runs into names[]
  [ -f "$out/runs.tsv" ] || die "$out: not a sweep folder (no runs.tsv)"
  mapfile -t names < <(awk -F '\t' 'NR > 1 { print $1 }' "$out/runs.tsv")
}

show_status() {
  local i counts='' s
  declare -A count
  printf '%-5s %-28s %-13s %s\n' index run state detail
  for i in "${!names[@]}"; do
    state_of "$out/runs/${names[i]}"
    count[$state]=$((${count[$state]:-0} + 1))
    printf '%-5s %-28s %-13s %s\n' "$i" "${names[i]}" "$state" "$detail"
  done
  for s in finished running checkpointed failed pending; do
    [ -z "${count[$s]:-}" ] || counts+="${counts:+, }${count[$s]} $s"
  done
  echo "$out: ${#names[@]} runs: $counts"
}

report() { # [quiet]: the table on stdout unless quiet
  local py=${PYTHON:-python3}
  [ -n "${PYTHON:-}" ] || [ ! -x "$root/build/venv/bin/python" ] || py=$root/build/venv/bin/python
  [ -n "$columns" ] || columns=$(cat "$out/report" 2>/dev/null)
  "$py" "$root/postprocess/sweep_table.py" "$out" ${columns:+--columns "${columns// /,}"} \
    --csv "$out/summary.csv" --markdown "$out/summary.md" >"$tmp/table" || return 1
  [ -n "${1:-}" ] || cat "$tmp/table"
  echo "$out/summary.csv, $out/summary.md"
}

# ---- running --------------------------------------------------------------
queue=() nfailed=0
select_queue() {
  local i
  for i in "${!names[@]}"; do
    state_of "$out/runs/${names[i]}"
    case $state in
      pending | checkpointed) queue+=("$i") ;;
      failed) [ $retry = 1 ] && queue+=("$i") || nfailed=$((nfailed + 1)) ;;
    esac
  done
}

array_spec() { # the indices as Slurm ranges: 0-3,5,7-8
  local spec='' lo='' prev='' i
  for i in "$@" end; do
    if [ -n "$prev" ] && [ "$i" != end ] && [ "$i" = $((prev + 1)) ]; then
      prev=$i
      continue
    fi
    [ -z "$lo" ] || spec+="${spec:+,}$lo$([ "$prev" = "$lo" ] || echo "-$prev")"
    lo=$i prev=$i
  done
  echo "$spec"
}

submit() {
  local base opts job i
  base=$(basename "$out")
  opts=(--job-name="sweep-$base" --output="$out/slurm-%A_%a.log")
  [ -z "$ranks" ] || opts+=(--ntasks="$ranks")
  opts+=(${sbatch_opts[@]+"${sbatch_opts[@]}"})
  local line=(sbatch --array="$(array_spec "${queue[@]}")" "${opts[@]}" jobs/sweep.sbatch "$out")
  if [ $dry = 1 ]; then
    printf '%q' "${line[0]}" && printf ' %q' "${line[@]:1}" && echo
    return
  fi
  command -v sbatch >/dev/null 2>&1 || die "no sbatch here: run the sweep with --local N, or --dry-run"
  printf '%s\n' "${opts[@]}" | atomic "$out/sbatch.args" || die "cannot write $out/sbatch.args"
  job=$(cd "$root" && "${line[0]}" --parsable "${line[@]:1}") || die "sbatch failed"
  job=${job%%;*}
  for i in "${queue[@]}"; do echo "queued - ${job}_$i" >"$out/runs/${names[i]}/running"; done
  echo "submitted job array $job: ${#queue[@]} runs; jobs/sweep.sh status $out"
}

run_local() {
  local i stopped=0 pids=()
  . "$root/jobs/launch.sh"
  [ -n "${MPIRUN:-}" ] || MPIRUN=$(salto_mpirun)
  export MPIRUN NP=${ranks:-2}
  # Each task in its own process group: a Ctrl-C reaches only this script,
  # which asks every task to checkpoint and stop.
  set -m
  trap 'stopped=1; for p in "${pids[@]}"; do kill -TERM $p 2>/dev/null; done' INT TERM
  for i in "${queue[@]}"; do
    while [ $stopped = 0 ] && [ "$(jobs -rp | wc -l)" -ge "$nlocal" ]; do wait -n; done
    [ $stopped = 0 ] || break
    (cd "$root" && exec jobs/sweep.sbatch "$out" "$i") </dev/null &
    pids+=($!)
  done
  while [ "$(jobs -rp | wc -l)" -gt 0 ]; do wait; done
  set +m
  trap - INT TERM
  if [ $stopped = 1 ]; then
    echo "sweep.sh: stopped; run the same command again to continue" >&2
    exit 4
  fi
}

failures() { # reports every failed run with the end of its log; returns 1 if there is one
  local i bad=0
  for i in "${!names[@]}"; do
    state_of "$out/runs/${names[i]}"
    [ "$state" = failed ] || continue
    bad=1
    echo "FAILED ${names[i]}: $detail; the end of its log $out/runs/${names[i]}/log:"
    salto_log "$out/runs/${names[i]}" | tail -n 15 | sed 's/^/  | /'
  done
  return $bad
}

# ---- main -----------------------------------------------------------------
case $cmd in
  status) read_runs && show_status && exit 0 ;;
  report) read_runs && { report || exit 1; } && exit 0 ;;
esac

parse_sweep
check_runs
compare_existing
echo "sweep $sweep: ${#names[@]} runs, every one checked; folder $out"
if [ $dry = 1 ]; then
  for c in "${!names[@]}"; do echo "  $c ${names[c]}: ${runs[c]}"; done
else
  prepare
fi
select_queue
[ $nfailed = 0 ] || echo "failed runs left as they are: $nfailed (--retry-failed runs them again)"
if [ ${#queue[@]} = 0 ]; then
  echo "nothing to run"
elif [ -n "$nlocal" ]; then
  echo "running ${#queue[@]} runs here, $nlocal at a time, ${ranks:-2} ranks each"
  run_local
else
  submit
  exit 0
fi
[ $dry = 0 ] || exit 0
show_status
# The table in full only where the sweep picks its columns: all of them are many.
quiet=$([ -n "$report_cols" ] || echo quiet)
report "$quiet" || echo "sweep.sh: the report failed (see above)" >&2
failures
