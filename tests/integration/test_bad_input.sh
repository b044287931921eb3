#!/usr/bin/env bash
# Every kind of bad input: one message "origin: key: what is wrong" on stderr,
# exit status 2, and nothing written (the output folder is never created).
set -u
. "$(dirname "$0")/../lib.sh"

good() {  # a valid scene whose output goes to $1
  cat <<EOS
[grid]
cells_x = 8
cells_y = 4
cells_z = 6
dx = 1 mm
[time]
dt = 0.1 s
duration = 1 s
[flow]
reference_velocity = 1 mm/s
[output]
dir = $1
EOS
}

# expect NAME PATTERN SCENE_TEXT [OVERRIDES...]: the message must match the
# extended regex PATTERN (anchored), be the only line, and nothing be written.
expect() {
  local name=$1 pattern=$2 text=$3
  shift 3
  local scene="$WORK/$name.ini" out="$WORK/$name-out"
  printf '%s\n' "$text" >"$scene"
  $SALTO_MPIRUN --quiet -np 2 "$SALTO" "$scene" "$@" >"$WORK/$name.stdout" 2>"$WORK/$name.stderr"
  local rc=$?
  local msg
  msg=$(grep -v -e '^-\{20,\}' -e 'mpirun\|Primary job\|Process name\|Exit code\|process returned\|the job to be\|job has been aborted' "$WORK/$name.stderr")
  if [ "$rc" != 2 ]; then
    fail "$name: exit status $rc, not 2"; cat "$WORK/$name.stderr"
  elif [ "$(printf '%s\n' "$msg" | wc -l)" != 1 ] || ! printf '%s\n' "$msg" | grep -Eq "^$pattern\$"; then
    fail "$name: message '$msg' does not match '$pattern'"
  elif [ -e "$out" ]; then
    fail "$name: the output folder was created"
  else
    pass "$name: $msg"
  fi
}

S="$WORK"
B=tests/scenes/bad
: >"$WORK/file"
expect unknown_section "$S/unknown_section.ini:1: bogus: unknown section" "[bogus]
$(good "$WORK/unknown_section-out")"
expect unknown_key "$S/unknown_key.ini:5: grid.dy: unknown key.*" "$(good "$WORK/unknown_key-out" | sed 's/^dx = 1 mm/dy = 1 mm/')"
expect malformed_number "$S/malformed_number.ini:7: time.dt: '0.1.2 s' is not a number" "$(good "$WORK/malformed_number-out" | sed 's/^dt = 0.1 s/dt = 0.1.2 s/')"
expect malformed_int "$S/malformed_int.ini:2: grid.cells_x: '8.5' is not a whole number" "$(good "$WORK/malformed_int-out" | sed 's/^cells_x = 8/cells_x = 8.5/')"
expect wrong_unit "$S/wrong_unit.ini:5: grid.dx: unit 'mm/s' is not m" "$(good "$WORK/wrong_unit-out" | sed 's/^dx = 1 mm/dx = 1 mm\/s/')"
expect missing_key "$S/missing_key.ini: time.dt: required key missing" "$(good "$WORK/missing_key-out" | grep -v '^dt =')"
expect negative_size "$S/negative_size.ini:5: grid.dx: value -0.001 is out of range \(0, inf\)" "$(good "$WORK/negative_size-out" | sed 's/^dx = 1 mm/dx = -1 mm/')"
expect negative_cells "$S/negative_cells.ini:3: grid.cells_y: value -4 is out of range \[1, 1000000000\]" "$(good "$WORK/negative_cells-out" | sed 's/^cells_y = 4/cells_y = -4/')"
expect tau_not_above_half "$S/tau_not_above_half.ini:7: time.dt: gives tau - 1/2 = .* not above 1e-06.*" "$(good "$WORK/tau_not_above_half-out" | sed 's/^dt = 0.1 s/dt = 1e-12 s/')"
expect tau_viscosity_override "command line: fluid.viscosity: gives tau - 1/2 = .* not above 1e-06.* raise time.dt above .* or fluid.viscosity above .* or refine grid.dx below .* m" "$(good "$WORK/tau_viscosity_override-out")" fluid.viscosity=1e-15
expect mach_above_limit "$S/mach_above_limit.ini:7: time.dt: gives Mach .* above flow.max_mach = 0.3.*" "$(good "$WORK/mach_above_limit-out" | sed 's/^reference_velocity = 1 mm\/s/reference_velocity = 10 mm\/s/')"
expect initial_vacuum "command line: initial.pressure: gives a lattice density of -29: it must be above 0" "$(good "$WORK/initial_vacuum-out")" initial.pressure=-1
expect override_unknown "command line: fluid.viscosty: unknown key.*" "$(good "$WORK/override_unknown-out")" fluid.viscosty=1e-6
expect override_malformed "command line: grid.cells_x: 'many' is not a whole number" "$(good "$WORK/override_malformed-out")" grid.cells_x=many
expect trt_magic_zero "command line: collision.magic: TRT needs a magic parameter above 0 \(3/16 is usual\)" "$(good "$WORK/trt_magic_zero-out")" collision.operator=trt collision.magic=0
expect override_no_equals "command line: 'grid.cells_x': expected section.key=value" "$(good "$WORK/override_no_equals-out")" grid.cells_x
expect output_not_writable "command line: output.dir: '$WORK/file' is not a folder" "$(good "$WORK/output_not_writable-out")" output.dir="$WORK/file/sub"
# The time average: a first sample after the end, one sample only, a negative
# interval, an interval without an average.
expect mean_beyond "$S/mean_beyond.ini:13: output\.mean_from: 2 s is beyond the run's end at 1 s \(time\.duration\): no sample" "$(good "$WORK/mean_beyond-out")
mean_from = 2 s"
expect mean_one_sample "$S/mean_one_sample.ini:14: output\.mean_interval: gives 6 steps \(0\.6 s\) between samples, and the run ends 4 steps after the first at 0\.6 s: one sample, no average" "$(good "$WORK/mean_one_sample-out")
mean_from = 0.5 s
mean_interval = 0.6 s"
expect mean_interval_negative "$S/mean_interval_negative.ini:14: output\.mean_interval: value -1 is out of range \[0, inf\)" "$(good "$WORK/mean_interval_negative-out")
mean_from = 0 s
mean_interval = -1 s"
expect mean_interval_alone "$S/mean_interval_alone.ini:13: output\.mean_interval: is set, but output\.mean_from is not: no average to sample" "$(good "$WORK/mean_interval_alone-out")
mean_interval = 0.2 s"
expect snapshot_field_unknown "command line: output\.snapshot_fields: 'vorticity' is not a field: density, pressure, velocity, solid or grain_id" "$(good "$WORK/snapshot_field_unknown-out")" "output.snapshot_fields=velocity,vorticity"
expect snapshot_fields_empty "command line: output\.snapshot_fields: names no field" "$(good "$WORK/snapshot_fields_empty-out")" "output.snapshot_fields=,"
expect snapshot_box_beyond "command line: output\.snapshot_box_y_max: 5 mm is beyond the domain's 4 mm" "$(good "$WORK/snapshot_box_beyond-out")" output.snapshot_region=box "output.snapshot_box_x_max=8 mm" "output.snapshot_box_y_max=5 mm" "output.snapshot_box_z_max=6 mm"
expect snapshot_box_empty "command line: output\.snapshot_box_z_max: the box \[2\.6, 3\.4\] mm holds no cell centre along z \(cells are 1 mm\)" "$(good "$WORK/snapshot_box_empty-out")" output.snapshot_region=box "output.snapshot_box_x_max=8 mm" "output.snapshot_box_y_max=4 mm" "output.snapshot_box_z_min=2.6 mm" "output.snapshot_box_z_max=3.4 mm"

# Outside the measured stability map: BGK at tau - 1/2 = 3e-4, grid Reynolds number 1000.
expect stability_refused "$S/stability_refused\.ini:7: time\.dt: the grid Reynolds number U dx / nu = 1000 \(tau - 1/2 = 0\.0003, Mach 0\.173\) is above [0-9.]+, the largest measured stable for bgk with Smagorinsky C = 0 \(input/stability_map\.csv: Taylor-Green at Re 1600\); raise tau .*flow\.force_unstable = true" "$(good "$WORK/stability_refused-out")" "fluid.viscosity=1e-9 m2/s"
expect stability_map_missing "command line: flow\.stability_map: $B/absent_map\.csv: cannot read: No such file or directory \(none skips the check\)" "$(good "$WORK/stability_map_missing-out")" flow.stability_map=$B/absent_map.csv
# A map's pipe rows hold only for scenes with a pipe, and then where they are the lower limit.
printf '%s\n' "operator,smagorinsky,mach,tau_min,grid_reynolds_max,steps,cells,case" \
  "bgk,0,0.1,0.5,1e9,100,32,taylor_green" "bgk,0,0.1,0.5,0.01,100,601526,pipe" >"$WORK/map_pipe.csv"
expect stability_refused_pipe "$S/stability_refused_pipe\.ini:[0-9]+: time\.dt: the grid Reynolds number U dx / nu = [0-9.]+ \(tau - 1/2 = [0-9.]+, Mach [0-9.]+\) is above 0\.01, the largest measured stable for bgk with Smagorinsky C = 0 \($WORK/map_pipe\.csv: the coarse paper pipe with a grain\); raise tau .*" "$(cat tests/scenes/pipe_flux.ini)" collision.operator=bgk flow.stability_map="$WORK/map_pipe.csv" output.dir="$WORK/stability_refused_pipe-out"
if $SALTO_MPIRUN --quiet -np 1 "$SALTO" --check "$WORK/stability_map_missing.ini" flow.stability_map="$WORK/map_pipe.csv" >/dev/null 2>&1; then
  pass "a scene without a pipe is not held to the map's pipe rows"
else
  fail "a scene without a pipe was refused by the map's pipe rows"
fi
printf '%s\n' "operator,smagorinsky,mach,tau_min,grid_reynolds_max,steps,cells,case" \
  "bgk,0,0.1,0.5,90,100,32,channel" >"$WORK/map_case.csv"
expect stability_map_case "$WORK/map_case\.csv:2: 'bgk,0,0\.1,0\.5,90,100,32,channel': the case \(column 8\) is not taylor_green or pipe" "$(good "$WORK/stability_map_case-out")" flow.stability_map=$WORK/map_case.csv

# initial.kind = field: the file (line 15, after good's 12 lines and two more)
# must be a salto domain snapshot of the same box.
field() { # OUT FILE: good's scene started from FILE
  printf '%s\n[initial]\nkind = field\nfile = %s\n' "$(good "$1")" "$2"
}
good "$WORK/box10" >"$WORK/box10.ini"
$SALTO_MPIRUN --quiet -np 2 "$SALTO" "$WORK/box10.ini" grid.cells_x=10 \
  "output.snapshot_interval=1 s" output.snapshot_region=central_plane \
  >/dev/null 2>&1 || fail "the run that writes a 10 mm box's fields.h5 failed"
expect field_missing "$S/field_missing\.ini:15: initial\.file: $WORK/absent\.h5: No such file or directory" "$(field "$WORK/field_missing-out" "$WORK/absent.h5")"
expect field_not_hdf5 "$S/field_not_hdf5\.ini:15: initial\.file: $WORK/file: cannot open: missing, truncated or not HDF5" "$(field "$WORK/field_not_hdf5-out" "$WORK/file")"
expect field_plane "$S/field_plane\.ini:15: initial\.file: $WORK/box10/snapshots/snap_000000\.h5 is not a salto fields\.h5: no whole domain's density, velocity and solid \(region 'central_plane'\)" "$(field "$WORK/field_plane-out" "$WORK/box10/snapshots/snap_000000.h5")"
expect field_other_box "$S/field_other_box\.ini:15: initial\.file: $WORK/box10/fields\.h5 holds a box of 10 x 4 x 6 mm \(10 x 4 x 6 cells of 1 mm\), the grid is 8 x 4 x 6 mm \(8 x 4 x 6 cells of 1 mm\): they must agree within a cell of the coarser" "$(field "$WORK/field_other_box-out" "$WORK/box10/fields.h5")"
expect field_without_file "command line: initial\.kind: field needs initial\.file, the fields\.h5 to start from" "$(good "$WORK/field_without_file-out")" initial.kind=field

# A file that cannot be read.
$SALTO_MPIRUN --quiet -np 2 "$SALTO" "$WORK/absent.ini" >/dev/null 2>"$WORK/absent.stderr"
rc=$?
if [ "$rc" = 2 ] && grep -q "^$WORK/absent.ini: cannot read: No such file or directory$" "$WORK/absent.stderr"; then
  pass "unreadable_file: $(head -1 "$WORK/absent.stderr")"
else
  fail "unreadable_file: exit $rc"; cat "$WORK/absent.stderr"
fi
# The conduit: a pipe along x with a packed bed, a profile inlet and an outlet.
# Paths are from the working folder, the repository root (as in run_all.sh).
conduit() {  # a valid conduit scene whose output goes to $1
  cat <<EOS
[grid]
cells_x = 24
cells_y = 20
cells_z = 20
dx = 2 mm
periodic_x = false
periodic_y = false
periodic_z = false
[time]
dt = 200 us
duration = 2 ms
[flow]
reference_velocity = 0.74 m/s
[pipe]
diameter = 40 mm
[bed]
layers = 2
sphere_radius = 3 mm
[inlet]
profile = input/profiles/q0.58.csv
[outlet]
kind = convective
[output]
dir = $1
[collision]
smagorinsky = 0.17
EOS
}
B=tests/scenes/bad
conduit "$WORK/conduit-out" >"$WORK/conduit.ini"
if $SALTO_MPIRUN --quiet -np 2 "$SALTO" "$WORK/conduit.ini" >"$WORK/conduit.log" 2>&1; then
  pass "conduit_base: the valid conduit scene runs"
else
  fail "conduit_base: the valid conduit scene exits $?"; cat "$WORK/conduit.log"
fi
[ ! -e "$B/absent.csv" ] || fail "profile_missing: $B/absent.csv exists"
expect profile_missing "$B/absent\.csv: cannot read: No such file or directory" "$(conduit "$WORK/profile_missing-out")" inlet.profile="$B/absent.csv"
expect profile_malformed "$B/profile_malformed\.csv:3: '10,0\.5;0\.6': expected two numbers h_mm,u_m_per_s" "$(conduit "$WORK/profile_malformed-out" | sed "s|^profile = .*|profile = $B/profile_malformed.csv|")"
expect profile_not_increasing "$B/profile_not_increasing\.csv:4: height 15 mm is not above the previous row's 20 mm" "$(conduit "$WORK/profile_not_increasing-out")" inlet.profile="$B/profile_not_increasing.csv"
# Two hexagonal layers of 6 mm spheres: the bed top is 6 + 6 sqrt(2/3) = 10.899 mm.
expect profile_not_covering "$B/profile_short\.csv: heights 15-30 mm do not cover the free cross-section 10\.899-40 mm \(inlet\.profile\)" "$(conduit "$WORK/profile_not_covering-out" | sed "s|^profile = .*|profile = $B/profile_short.csv|")"
# Eight layers reach 6 + 7 x 6 sqrt(2/3) = 40.3 mm, above 40 - 6 mm.
expect bed_too_many_layers "$S/bed_too_many_layers\.ini:17: bed\.layers: 8 layers of 6 mm spheres reach 40\.3 mm above the invert, leaving less than one sphere diameter free under the top of the 40 mm pipe" "$(conduit "$WORK/bed_too_many_layers-out" | sed 's/^layers = 2/layers = 8/')"
# The bed shear's window (48 mm, 6 mm periods; by default 12-36 mm, a quarter in from each end).
expect shear_window_reversed "command line: bed\.shear_to: the bed shear's window 12-10 mm holds no whole bed period \(6 mm\)" "$(conduit "$WORK/shear_window_reversed-out")" "bed.shear_to=10 mm"
expect shear_window_beyond "command line: bed\.shear_from: 50 mm is beyond the 48 mm domain" "$(conduit "$WORK/shear_window_beyond-out")" "bed.shear_from=50 mm"
expect bed_spheres_too_big "command line: bed\.sphere_radius: 50 mm spheres do not fit in the 40 mm pipe" "$(conduit "$WORK/bed_spheres_too_big-out")" "bed.sphere_radius=25 mm"
expect inlet_flow_rate_mach "$S/inlet_flow_rate_mach\.ini:21: inlet\.flow_rate: gives an inlet velocity up to [0-9.]+ m/s, Mach [0-9.]+, above flow\.max_mach = 0\.3; lower time\.dt" "$(conduit "$WORK/inlet_flow_rate_mach-out" | sed 's|^profile = .*|&\nflow_rate = 5 L/s|')"
expect inlet_max_mach "$S/inlet_max_mach\.ini:20: inlet\.profile: gives an inlet velocity up to [0-9.]+ m/s, Mach [0-9.]+, above flow\.max_mach = 0\.1; lower time\.dt" "$(conduit "$WORK/inlet_max_mach-out")" flow.max_mach=0.1 flow.reference_velocity=0.5
expect inlet_periodic_x "$S/inlet_periodic_x\.ini:20: inlet\.profile: an inlet needs grid\.periodic_x = false" "$(conduit "$WORK/inlet_periodic_x-out" | sed 's/^periodic_x = false/periodic_x = true/')"
expect inlet_without_pipe "command line: inlet\.profile: needs pipe\.diameter \(heights are above the pipe's invert\)" "$(conduit "$WORK/inlet_without_pipe-out" | sed '/^diameter = /d; /^layers = /d; /^profile = /d')" inlet.profile=input/profiles/q0.58.csv
expect pipe_wider_than_box "$S/pipe_wider_than_box\.ini:15: pipe\.diameter: 50 mm is wider than the box \(40 mm x 40 mm\)" "$(conduit "$WORK/pipe_wider_than_box-out" | sed 's/^diameter = 40 mm/diameter = 50 mm/')"
expect bed_file_malformed "$B/bed_malformed\.csv:3: '30,20,3': expected x_mm,y_mm,z_mm,r_mm with r > 0" "$(conduit "$WORK/bed_file_malformed-out" | sed "s|^layers = 2|file = $B/bed_malformed.csv|")"
expect bed_file_and_layers "command line: bed\.file: give either bed\.layers \(a packing\) or bed\.file, not both" "$(conduit "$WORK/bed_file_and_layers-out")" bed.file="$B/bed_one_sphere.csv"
# Grains: 8 mm (4 cells at dx = 2 mm, the smallest the coupling accepts).
G=(grains.source=scene "grains.diameter=8 mm" "grains.y=20 mm")
expect grain_too_small "$S/grain_too_small\.ini \(default\): grains\.diameter: 6 mm is 3 cells across at dx = 2 mm; the coupling needs at least 4 cells per diameter .*" "$(conduit "$WORK/grain_too_small-out")" grains.source=scene "grains.x=24 mm" "grains.y=20 mm" "grains.z=25 mm"
expect grain_in_bed "command line: grains\.z: the grain overlaps the bed sphere [0-9]+ at .* mm" "$(conduit "$WORK/grain_in_bed-out")" "${G[@]}" "grains.x=24 mm" "grains.z=8 mm"
expect grain_out_of_pipe "command line: grains\.z: the grain reaches 22\.38 mm from the pipe's axis, beyond its 20 mm radius" "$(conduit "$WORK/grain_out_of_pipe-out")" grains.source=scene "grains.diameter=8 mm" "grains.x=24 mm" "grains.y=33 mm" "grains.z=33 mm"
expect grain_out_of_box "command line: grains\.x: the grain at x = 2 mm reaches out of the box \[0, 48\] mm" "$(conduit "$WORK/grain_out_of_box-out")" "${G[@]}" "grains.x=2 mm" "grains.z=25 mm"
# Newton's drag at Re 1.2e5: v = sqrt(4/3 g d (rho_p/rho_f - 1) / 0.44) = 15.4 m/s.
expect grain_too_dense "$S/grain_too_dense\.ini:10: time\.dt: the grains \(8 mm, 1e\+06 kg/m3, in 1e-06 m2/s\) settle at 15\.4 m/s, the terminal velocity of the standard drag curve at Re 1\.23e\+05: Mach [0-9.]+ at this time step, above flow\.max_mach = 0\.3; lower time\.dt below [0-9.e-]+ s, or give grains\.settling_velocity where they settle slower \(in a narrow box, among other grains\)" "$(conduit "$WORK/grain_too_dense-out")" "${G[@]}" "grains.x=24 mm" "grains.z=25 mm" "grains.density=1e6 kg/m3"
expect grain_settling_given "command line: grains\.settling_velocity: 100 m/s is Mach [0-9.]+ at this time step, above flow\.max_mach = 0\.3: lower time\.dt below [0-9.e-]+ s" "$(conduit "$WORK/grain_settling_given-out")" "${G[@]}" "grains.x=24 mm" "grains.z=25 mm" "grains.settling_velocity=100"
expect grain_roughness "command line: grains\.roughness: 5 mm is not below the lubrication's range, grains\.lubrication_range = 2 mm" "$(conduit "$WORK/grain_roughness-out")" "${G[@]}" "grains.x=24 mm" "grains.z=25 mm" grains.lubrication=nguyen_ladd "grains.roughness=5 mm"
expect grain_contact_model "command line: grains\.contact_model: 'soft' is not one of impulse\|linear\|hertz" "$(conduit "$WORK/grain_contact_model-out")" "${G[@]}" "grains.x=24 mm" "grains.z=25 mm" grains.contact_model=soft
expect grain_soft_inelastic "command line: grains\.restitution: a soft contact \(grains\.contact_model = linear\) needs a restitution above 0" "$(conduit "$WORK/grain_soft_inelastic-out")" "${G[@]}" "grains.x=24 mm" "grains.z=25 mm" grains.contact_model=linear grains.restitution=0
expect grain_soft_stokes "command line: grains\.restitution_model: stokes sets the restitution of impulses; a soft contact \(grains\.contact_model = hertz\) takes grains\.restitution" "$(conduit "$WORK/grain_soft_stokes-out")" "${G[@]}" "grains.x=24 mm" "grains.z=25 mm" grains.contact_model=hertz grains.restitution_model=stokes
expect grain_poisson "command line: grains\.poisson_ratio: value 0\.5 is out of range \[0, 0\.5\)" "$(conduit "$WORK/grain_poisson-out")" "${G[@]}" "grains.x=24 mm" "grains.z=25 mm" grains.poisson_ratio=0.5
expect grains_overlapping "$B/grains_overlap\.csv:3: grain 2: overlaps grain 1" "$(conduit "$WORK/grains_overlapping-out")" grains.source=file "grains.diameter=8 mm" grains.file=$B/grains_overlap.csv
expect grains_file_malformed "$B/grains_malformed\.csv:3: '30,20;25': expected x_mm,y_mm,z_mm\[,u_m/s,v_m/s,w_m/s\[,release_s >= 0\]\]" "$(conduit "$WORK/grains_file_malformed-out")" grains.source=file "grains.diameter=8 mm" grains.file=$B/grains_malformed.csv
expect grains_file_missing "command line: grains\.source: file needs grains\.file" "$(conduit "$WORK/grains_file_missing-out")" grains.source=file "grains.diameter=8 mm"
# The grain source (grains.source_rate): its region, its speed, its count, its patience.
SRC=(grains.source_rate=50 "grains.diameter=8 mm" "grains.source_x_min=10 mm" "grains.source_x_max=30 mm" "grains.source_height_min=5 mm" "grains.source_height_max=10 mm")
expect source_x_reversed "$S/source_x_reversed\.ini:30: grains\.source_x_max: 5 mm is not above grains\.source_x_min = 10 mm" "$(conduit "$WORK/source_x_reversed-out")
[grains]
source_rate = 50
source_x_min = 10 mm
source_x_max = 5 mm
source_height_min = 5 mm
source_height_max = 10 mm" "grains.diameter=8 mm"
expect source_beyond_box "command line: grains\.source_x_max: the region \[10, 60\] mm along x reaches beyond the 4 to 44 mm the box leaves the grains' centres" "$(conduit "$WORK/source_beyond_box-out")" "${SRC[@]}" "grains.source_x_max=60 mm"
expect source_heights_reversed "command line: grains\.source_height_max: 4 mm is below grains\.source_height_min = 5 mm" "$(conduit "$WORK/source_heights_reversed-out")" "${SRC[@]}" "grains.source_height_max=4 mm"
expect source_too_high "command line: grains\.source_height_max: 30 mm above the bed puts a grain's centre within a radius and the contact gap of the pipe's top" "$(conduit "$WORK/source_too_high-out")" "${SRC[@]}" "grains.source_height_max=30 mm"
expect source_too_wide "command line: grains\.source_width: 45 mm is wider than the [0-9.]+ mm the pipe leaves the grains' centres" "$(conduit "$WORK/source_too_wide-out")" "${SRC[@]}" "grains.source_width=45 mm"
expect source_in_bed "command line: grains\.source_height_min: no place clear of the bed and the pipe's wall in 200 draws for the source's grain 1: the release region lies in them" "$(conduit "$WORK/source_in_bed-out")" "${SRC[@]}" "grains.source_height_min=0 mm" "grains.source_height_max=0 mm"
expect source_count_zero "command line: grains\.source_count: value 0 is out of range \[1, 100000\]" "$(conduit "$WORK/source_count_zero-out")" "${SRC[@]}" grains.source_count=0
expect source_patience_negative "command line: grains\.source_patience: value -1 is out of range \[0, inf\)" "$(conduit "$WORK/source_patience_negative-out")" "${SRC[@]}" grains.source_patience=-1
expect source_too_fast "command line: grains\.source_velocity_x: 100 m/s is Mach [0-9.]+ at this time step, above flow\.max_mach = 0\.3" "$(conduit "$WORK/source_too_fast-out")" "${SRC[@]}" grains.source_velocity=given grains.source_velocity_x=100
expect source_velocity_rule "command line: grains\.source_velocity: 'fluid' is not one of rest\|given\|spread" "$(conduit "$WORK/source_velocity_rule-out")" "${SRC[@]}" grains.source_velocity=fluid
finish
