/* The scene binder: the table of every key salto reads, and the translation of
 * a validated scene into plain options in lattice units. */
#include <errno.h>
#include <inttypes.h>
#include <math.h>
#include <stdlib.h>
#include <stdio.h>
#include <string.h>
#include <sys/stat.h>

#include "error.h"
#include "io.h"
#include "lattice.h"
#include "profile.h"
#include "options.h"

#define INF HUGE_VAL
#define COUNT 1e9

/* Smallest tau - 1/2 that still means a resolved viscosity; the stability of
 * small tau is a property of the operator, checked apart from this. */
static const double TAU_MARGIN = 1e-6;

const scene_key_t sim_keys[] = {
    {"grid", "cells_x", SCENE_INT, "", NULL, 1, COUNT, 0, 0, NULL, "cells along x (streamwise, split over the ranks)"},
    {"grid", "cells_y", SCENE_INT, "", NULL, 1, COUNT, 0, 0, NULL, "cells along y"},
    {"grid", "cells_z", SCENE_INT, "", NULL, 1, COUNT, 0, 0, NULL, "cells along z (vertical)"},
    {"grid", "dx", SCENE_REAL, "m", NULL, 0, INF, 1, 0, NULL, "cell size"},
    {"grid", "periodic_x", SCENE_BOOL, "", "true", 0, 0, 0, 0, NULL, "periodic along x; otherwise a bounce-back wall half a cell outside"},
    {"grid", "periodic_y", SCENE_BOOL, "", "true", 0, 0, 0, 0, NULL, "periodic along y; otherwise a bounce-back wall half a cell outside"},
    {"grid", "periodic_z", SCENE_BOOL, "", "true", 0, 0, 0, 0, NULL, "periodic along z; otherwise a bounce-back wall half a cell outside"},
    {"fluid", "density", SCENE_REAL, "kg/m3", "1000", 0, INF, 1, 0, NULL, "density"},
    {"fluid", "hold_density_interval", SCENE_INT, "", "0", 0, COUNT, 0, 0, NULL, "steps between the uniform shifts of every fluid cell's density that bring the fluid's mean density back to the reference (fluid.density), rounded up to an even number: the pressure level, which a velocity inlet and a convective outlet leave free (the start alone compresses the fluid by about u/c); 0: left free"},
    {"fluid", "viscosity", SCENE_REAL, "m2/s", "1.0e-6", 0, INF, 1, 0, NULL, "kinematic viscosity (water at 20 C: 1.0e-6)"},
    {"time", "dt", SCENE_REAL, "s", NULL, 0, INF, 1, 0, NULL, "time step; sets tau and the Mach number"},
    {"time", "duration", SCENE_REAL, "s", NULL, 0, INF, 1, 0, NULL, "simulated time; the step count is rounded up to an even number"},
    {"collision", "operator", SCENE_CHOICE, "", "bgk", 0, 0, 0, 0, "bgk|trt|mrt|regularized", "collision operator: the paper's BGK (Eqs. 1-3), two-relaxation-time, multiple-relaxation-time (d'Humieres et al. 2002), regularized (Latt and Chopard 2006)"},
    {"collision", "magic", SCENE_REAL, "", "0.1875", 0, INF, 0, 0, NULL, "TRT and MRT: the product Lambda of the odd and even relaxation times (3/16 puts halfway walls exactly half-way); MRT with 0: the fixed odd rates of d'Humieres et al. 2002"},
    {"collision", "smagorinsky", SCENE_REAL, "", "0", 0, 1, 0, 0, NULL, "Smagorinsky constant of the subgrid model (0.1-0.2 for LES; 0: none)"},
    {"forcing", "acceleration_x", SCENE_REAL, "m/s2", "0", -INF, INF, 0, 0, NULL, "body acceleration along x (Guo forcing), e.g. a pressure gradient over the density"},
    {"forcing", "acceleration_y", SCENE_REAL, "m/s2", "0", -INF, INF, 0, 0, NULL, "body acceleration along y"},
    {"forcing", "acceleration_z", SCENE_REAL, "m/s2", "0", -INF, INF, 0, 0, NULL, "body acceleration along z"},
    {"forcing", "flow_rate", SCENE_REAL, "m3/s", "0", 0, INF, 0, 0, NULL, "the flow rate a controller holds along a periodic x by setting the acceleration along x (starting from forcing.acceleration_x), as a pump holds a flume's discharge; 0: the acceleration as given"},
    {"forcing", "control_time", SCENE_REAL, "s", "0.05", 0, INF, 1, 0, NULL, "with forcing.flow_rate: the controller's time constant T (Kp = 2/T, Ki = 1/T^2 on the bulk velocity): the flow rate settles within a few T; shorter than the flow's own adjustment to the drag (D/u*)"},
    {"forcing", "control_interval", SCENE_INT, "", "10", 1, COUNT, 0, 0, NULL, "with forcing.flow_rate: steps between the controller's measurements of the flow rate, rounded up to an even number"},
    {"initial", "kind", SCENE_CHOICE, "", "rest", 0, 0, 0, 0, "rest|uniform|taylor_green|field", "initial flow: at rest, uniform velocity, a Taylor-Green vortex (cubic periodic box), or another run's flow field (initial.file)"},
    {"initial", "file", SCENE_STRING, "", "none", 0, 0, 0, 0, NULL, "initial.kind = field: the fields.h5 (or a domain snapshot with density, velocity and solid) of a run of the same box at any cell size, interpolated trilinearly onto this grid (docs/conduit.md)"},
    {"initial", "velocity_x", SCENE_REAL, "m/s", "0", -INF, INF, 0, 0, NULL, "uniform initial velocity along x"},
    {"initial", "velocity_y", SCENE_REAL, "m/s", "0", -INF, INF, 0, 0, NULL, "uniform initial velocity along y"},
    {"initial", "velocity_z", SCENE_REAL, "m/s", "0", -INF, INF, 0, 0, NULL, "uniform initial velocity along z"},
    {"initial", "pressure", SCENE_REAL, "Pa", "0", -INF, INF, 0, 0, NULL, "uniform pressure of the initial state above the reference density's (fluid.density): the lattice density starts at 1 + p / (cs^2 fluid.density (dx/dt)^2)"},
    {"initial", "amplitude", SCENE_REAL, "m/s", "0", 0, INF, 0, 0, NULL, "velocity amplitude of the Taylor-Green vortex"},
    {"pipe", "diameter", SCENE_REAL, "m", "0", 0, INF, 0, 0, NULL, "inner diameter of a circular pipe along x, centred in the y-z box; 0: no pipe"},
    {"bed", "layers", SCENE_INT, "", "0", 0, 1000, 0, 0, NULL, "layers of fixed spheres packed on the pipe floor; 0: no packed bed"},
    {"bed", "sphere_radius", SCENE_REAL, "m", "3 mm", 0, INF, 1, 0, NULL, "radius of the bed's spheres"},
    {"bed", "packing", SCENE_CHOICE, "", "hexagonal", 0, 0, 0, 0, "hexagonal|square", "in-layer lattice; each layer sits in the hollows of the one below"},
    {"bed", "jitter", SCENE_REAL, "m", "0", 0, INF, 0, 0, NULL, "random shift of each sphere along x and y, up to this, for an irregular bed"},
    {"bed", "seed", SCENE_INT, "", "1", 0, 4294967295.0, 0, 0, NULL, "seed of the jitter (the bed is the same on any number of ranks)"},
    {"bed", "shear_from", SCENE_REAL, "m", "0", 0, INF, 0, 0, NULL, "start along x of the window over which the bed shear is averaged, rounded to whole bed periods from there; 0: three bed periods in from the inlet (three grain diameters for a bed without a period; the whole length when x is periodic). The bed is cut at the ends and the inflow enters over it: summary.json's bed_shear_by_period shows how far that reaches"},
    {"bed", "shear_to", SCENE_REAL, "m", "0", 0, INF, 0, 0, NULL, "end along x of the bed shear's window (the whole bed periods from bed.shear_from that fit before it); 0: as far in from the outlet end"},
    {"bed", "file", SCENE_STRING, "", "none", 0, 0, 0, 0, NULL, "CSV of spheres x_mm,y_mm,z_mm,r_mm instead of a packing; none: packed"},
    {"walls", "scheme", SCENE_CHOICE, "", "halfway", 0, 0, 0, 0, "halfway|interpolated", "halfway bounce-back (staircase, the paper's Eq. 4) or interpolated (Bouzidi et al. 2001, exact wall distance)"},
    {"inlet", "profile", SCENE_STRING, "", "none", 0, 0, 0, 0, NULL, "CSV of u(h): height above the invert in mm, velocity in m/s (paths from the working folder); none: closed end"},
    {"inlet", "velocity", SCENE_REAL, "m/s", "0", 0, INF, 0, 0, NULL, "a uniform stream over the whole inlet plane, for a box without a pipe (drag on a sphere); 0: none"},
    {"inlet", "kind", SCENE_CHOICE, "", "velocity", 0, 0, 0, 0, "velocity|equilibrium", "velocity: moving-wall bounce-back, the inflow is the profile's exactly; equilibrium: the profile's equilibrium populations (the paper's)"},
    {"inlet", "flow_rate", SCENE_REAL, "m3/s", "0", 0, INF, 0, 0, NULL, "flow rate the inlet carries (the profile's shape scaled to it); 0: the profile's own, integrated over the free cross-section"},
    {"inlet", "ramp_time", SCENE_REAL, "s", "0", 0, INF, 0, 0, NULL, "the inlet velocity rises from rest over this time (cosine ramp)"},
    {"outlet", "kind", SCENE_CHOICE, "", "none", 0, 0, 0, 0, "none|extrapolation|zou_he|convective", "outlet at the x end: extrapolation (the paper's Eq. 7), Zou-He at density 1, convective; none: closed end"},
    {"grains", "density", SCENE_REAL, "kg/m3", "2540", 0, INF, 1, 0, NULL, "density of the moving grains (glass; also the Shields number's)"},
    {"grains", "diameter", SCENE_REAL, "m", "6 mm", 0, INF, 1, 0, NULL, "diameter of the moving grains (also the grain Reynolds and Shields numbers')"},
    {"grains", "source", SCENE_CHOICE, "", "none", 0, 0, 0, 0, "none|scene|file", "moving grains: none; scene: one grain at grains.x, y, z; file: the rows of grains.file"},
    {"grains", "file", SCENE_STRING, "", "none", 0, 0, 0, 0, NULL, "CSV of grains x_mm,y_mm,z_mm[,u,v,w in m/s[,release time in s]], a header line and # comments allowed"},
    {"grains", "x", SCENE_REAL, "m", "0", -INF, INF, 0, 0, NULL, "centre of the scene's grain from the box's lower corner (x streamwise)"},
    {"grains", "y", SCENE_REAL, "m", "0", -INF, INF, 0, 0, NULL, "centre of the scene's grain, y (the pipe's axis is at cells_y dx / 2)"},
    {"grains", "z", SCENE_REAL, "m", "0", -INF, INF, 0, 0, NULL, "centre of the scene's grain, z (up; the pipe's invert is at (cells_z dx - diameter) / 2)"},
    {"grains", "velocity_x", SCENE_REAL, "m/s", "0", -INF, INF, 0, 0, NULL, "velocity of the scene's grain at its release, x"},
    {"grains", "velocity_y", SCENE_REAL, "m/s", "0", -INF, INF, 0, 0, NULL, "velocity of the scene's grain at its release, y"},
    {"grains", "velocity_z", SCENE_REAL, "m/s", "0", -INF, INF, 0, 0, NULL, "velocity of the scene's grain at its release, z"},
    {"grains", "release_time", SCENE_REAL, "s", "0", 0, INF, 0, 0, NULL, "when the scene's grain enters the flow"},
    {"grains", "source_rate", SCENE_REAL, "1/s", "0", 0, INF, 0, 0, NULL, "a source releasing grains at this rate (grains per second), besides those of grains.source, into the region grains.source_x_*, source_height_*, source_width, from grains.source_start; a release whose place a moving grain takes waits until it is clear, moving on to another place every grains.source_patience (docs/scenes.md); 0: none"},
    {"grains", "source_count", SCENE_INT, "", "100", 1, 100000, 0, 0, NULL, "source_rate: the most grains the source releases (the release times of all of them are fixed by the scene, whatever time.duration)"},
    {"grains", "source_start", SCENE_REAL, "s", "0", 0, INF, 0, 0, NULL, "source_rate: the first release; grain k of the source (from 0) is due at source_start + k / source_rate"},
    {"grains", "source_x_min", SCENE_REAL, "m", "0", 0, INF, 0, 0, NULL, "source_rate: the release region's start along x (grain centres)"},
    {"grains", "source_x_max", SCENE_REAL, "m", "0", 0, INF, 0, 0, NULL, "source_rate: the release region's end along x, above source_x_min and within the box"},
    {"grains", "source_height_min", SCENE_REAL, "m", "0", 0, INF, 0, 0, NULL, "source_rate: the lowest release centre above the bed's top (the pipe's invert without a bed, the box's floor without a pipe)"},
    {"grains", "source_height_max", SCENE_REAL, "m", "0", 0, INF, 0, 0, NULL, "source_rate: the highest release centre above the bed's top, not below source_height_min"},
    {"grains", "source_width", SCENE_REAL, "m", "0", 0, INF, 0, 0, NULL, "source_rate: the release region's width across the flow (y), centred on the box's middle; 0: as wide as the box or the pipe allow"},
    {"grains", "source_patience", SCENE_REAL, "s", "0", 0, INF, 0, 0, NULL, "source_rate: a grain whose place is still taken this long after its due time is tried at the next of its 8 places (drawn with the first ones), and so on in turn; 0: one release interval, 1 / source_rate"},
    {"grains", "source_seed", SCENE_INT, "", "1", 0, 4294967295.0, 0, 0, NULL, "source_rate: seed of the release places (the same on any number of ranks)"},
    {"grains", "source_velocity", SCENE_CHOICE, "", "rest", 0, 0, 0, 0, "rest|given|spread", "source_rate: the velocity at release: rest; given, grains.source_velocity_x streamwise; spread, a streamwise speed drawn between 0.5 and 1 times source_velocity_x (the release ensemble's rule)"},
    {"grains", "source_velocity_x", SCENE_REAL, "m/s", "0", -INF, INF, 0, 0, NULL, "source_velocity = given or spread: the streamwise release speed"},
    {"grains", "coupling", SCENE_CHOICE, "", "ladd", 0, 0, 0, 0, "ladd|diffuse|hdbb", "bounce-back on the grains: ladd (moving-wall link bounce-back, Ladd 1994: exact in Couette flow, its drag independent of tau with TRT); diffuse (Ladd's returning mass sent back as the equilibrium at the wall's velocity, per cell); hdbb (the paper's Eq. 5, Krithivasan et al. 2014: bounce-back, then every population of a cell next to the grain set to the equilibrium at its density and the grain's velocity)"},
    {"grains", "surface", SCENE_CHOICE, "", "staircase", 0, 0, 0, 0, "staircase|interpolated", "where the bounce-back puts a grain's surface: half-way along each link (the staircase of its cells) or where the sphere crosses the link (Bouzidi et al. 2001, with the moving-wall term of Lallemand and Luo 2003)"},
    {"grains", "update", SCENE_CHOICE, "", "pair", 0, 0, 0, 0, "pair|step", "how often the grains move: every step pair with the pair's mean force, or every step"},
    {"grains", "cover_release", SCENE_INT, "", "8", 1, 1000, 0, 0, NULL, "the momentum of the cells a grain covers and uncovers reaches it over about this many grain updates (exponentially, exact in total); 1: all in the update where it happens"},
    {"grains", "refill", SCENE_CHOICE, "", "grad", 0, 0, 0, 0, "equilibrium|grad", "populations of a cell a grain uncovers: equilibrium, or Grad's approximation with the neighbours' stress (the paper's Eq. 6)"},
    {"grains", "momentum_exchange", SCENE_CHOICE, "", "standard", 0, 0, 0, 0, "standard|galilean", "force on a grain: momentum exchange (the paper's Eq. 8) or its Galilean-invariant form (Wen et al. 2014)"},
    {"grains", "restitution", SCENE_REAL, "", "1", 0, 1, 0, 0, NULL, "normal restitution coefficient of the contacts (the paper: about 1)"},
    {"grains", "friction", SCENE_REAL, "", "0.8", 0, INF, 0, 0, NULL, "Coulomb friction coefficient of the contacts (the paper: 0.8, glass)"},
    {"grains", "contact_gap", SCENE_REAL, "m", "0", 0, INF, 0, 0, NULL, "surfaces collide this far apart: the film of fluid between a grain and the bed is not resolved below a cell, and the lattice's film bounces the grain before it touches (the paper's scenes use one cell)"},
    {"grains", "restitution_model", SCENE_CHOICE, "", "constant", 0, 0, 0, 0, "constant|stokes", "normal restitution of a collision: constant, grains.restitution at any speed; stokes, lowered by the film of fluid, e = grains.restitution exp(-grains.stokes_scale / St) with St = m v_n / (6 pi mu a^2) of the approach (Legendre et al. 2006; Gondret et al. 2002: no rebound below St of about 10)"},
    {"grains", "stokes_scale", SCENE_REAL, "", "35", 0, INF, 1, 0, NULL, "restitution_model = stokes: St_e of e = e_dry exp(-St_e / St) (Legendre et al. 2006: 35)"},
    {"grains", "lubrication", SCENE_CHOICE, "", "none", 0, 0, 0, 0, "none|nguyen_ladd", "force of the film between a grain and what it approaches where the lattice does not resolve it: none, or the correction -6 pi mu a^2 (1/h - 1/h_c) v_n for gaps h below grains.lubrication_range (Nguyen and Ladd 2002; a = a1 a2 / (a1 + a2) between spheres, the grain's radius on a wall); it acts above grains.contact_gap only"},
    {"grains", "lubrication_range", SCENE_REAL, "m", "0", 0, INF, 0, 0, NULL, "lubrication: the gap h_c below which the correction acts (the lattice resolves the film above it); 0: one cell"},
    {"grains", "roughness", SCENE_REAL, "m", "3 um", 0, INF, 1, 0, NULL, "lubrication: the force is that of this gap at any narrower one (surface roughness; 3 um is 1e-3 of the paper's grain radius); below grains.lubrication_range"},
    {"grains", "contact_model", SCENE_CHOICE, "", "impulse", 0, 0, 0, 0, "impulse|linear|hertz", "how grains collide: impulse, instantaneous impulses with grains.restitution and grains.friction (the paper's Eq. 9); linear or hertz, a soft sphere's spring-dashpot (Cundall and Strack 1979; Hertz with Tsuji et al. 1992's damping) calibrated to grains.restitution, with a tangential spring held to the Coulomb limit grains.friction, in sub-steps of the grain step (a collision in 20) for dense beds and piles"},
    {"grains", "contact_time", SCENE_REAL, "s", "0", 0, INF, 0, 0, NULL, "contact_model = linear: how long a binary collision lasts, which sets each pair's stiffness and damping with grains.restitution (Costa et al. 2015); 0: ten lattice time steps"},
    {"grains", "youngs_modulus", SCENE_REAL, "Pa", "63e9", 0, INF, 1, 0, NULL, "contact_model = hertz: Young's modulus of the grains, the bed and the walls (glass: 63 GPa; a softer one takes fewer sub-steps)"},
    {"grains", "poisson_ratio", SCENE_REAL, "", "0.23", 0, 0.5, 0, 1, NULL, "contact_model = hertz: Poisson's ratio of the grains, the bed and the walls (glass: 0.23)"},
    {"grains", "settling_velocity", SCENE_REAL, "m/s", "0", 0, INF, 0, 0, NULL, "the grains' terminal velocity in still fluid, which the time step must follow below flow.max_mach; 0: solved from the standard drag curve (Schiller and Naumann, Cd = 24/Re (1 + 0.15 Re^0.687), 0.44 above Re 1000) at the grains' Reynolds number"},
    {"grains", "gravity", SCENE_REAL, "m/s2", "9.81", 0, INF, 0, 0, NULL, "gravity on the grains, along -z, less their buoyancy (the fluid itself carries no hydrostatic pressure)"},
    {"grains", "motion", SCENE_CHOICE, "", "free", 0, 0, 0, 0, "free|fixed|constant", "free: moved by the fluid, gravity and the contacts; fixed: held in place; constant: moved at the release velocity (to measure drag)"},
    {"grains", "trajectory_interval", SCENE_REAL, "s", "1 ms", 0, INF, 1, 0, NULL, "time between the samples of trajectories.h5"},
    {"grains", "measured_hop_height", SCENE_REAL, "m", "0", 0, INF, 0, 0, NULL, "the experiment's maximum hop height above the invert (the paper's Table 1), reported beside the simulated one; 0: none"},
    {"obstacle", "center_x", SCENE_REAL, "m", "0", -INF, INF, 0, 0, NULL, "centre of a fixed solid sphere, x"},
    {"obstacle", "center_y", SCENE_REAL, "m", "0", -INF, INF, 0, 0, NULL, "centre of a fixed solid sphere, y"},
    {"obstacle", "center_z", SCENE_REAL, "m", "0", -INF, INF, 0, 0, NULL, "centre of a fixed solid sphere, z"},
    {"obstacle", "radius", SCENE_REAL, "m", "0", 0, INF, 0, 0, NULL, "radius of the sphere; 0: no obstacle. Cells whose centre lies inside are solid; it wraps across periodic sides"},
    {"flow", "reference_velocity", SCENE_REAL, "m/s", NULL, 0, INF, 1, 0, NULL, "characteristic velocity for the Mach and Reynolds numbers"},
    {"flow", "reference_length", SCENE_REAL, "m", "0", 0, INF, 0, 0, NULL, "characteristic length for the Reynolds number; 0: the shortest side of the domain"},
    {"flow", "stability_map", SCENE_STRING, "", "input/stability_map.csv", 0, 0, 0, 0, NULL, "the measured stability map (jobs/stability_map.sh; docs/stability.md) the scene is checked against before it runs; none: no check"},
    {"flow", "force_unstable", SCENE_BOOL, "", "false", 0, 0, 0, 0, NULL, "run even where the grid Reynolds number is above the map's measured stable limit"},
    {"flow", "max_mach", SCENE_REAL, "", "0.3", 0, 0.3, 1, 0, NULL, "largest Mach number of the reference velocity accepted"},
    {"diagnostics", "reference", SCENE_CHOICE, "", "none", 0, 0, 0, 0, "none|plane_poiseuille|taylor_green|hagen_poiseuille", "analytic solution to measure the error against at the end (hagen_poiseuille: a periodic pipe driven along x)"},
    {"diagnostics", "check_interval", SCENE_INT, "", "100", 2, COUNT, 0, 0, NULL, "steps between stability checks (NaN, runaway velocity)"},
    {"run", "progress_interval", SCENE_INT, "", "1000", 2, COUNT, 0, 0, NULL, "steps between progress lines"},
    {"output", "dir", SCENE_STRING, "", "auto", 0, 0, 0, 0, NULL, "output folder; auto: output/<scene file name without .ini>"},
    {"output", "overwrite", SCENE_BOOL, "", "false", 0, 0, 0, 0, NULL, "a new run into a folder that holds another run's outputs removes them first (only the files salto writes); false: such a folder is refused"},
    {"output", "checkpoint_interval", SCENE_INT, "", "0", 0, COUNT, 0, 0, NULL, "steps between checkpoints (rounded up to diagnostics.check_interval; 0: only on SIGTERM or SIGUSR1)"},
    {"output", "fields", SCENE_BOOL, "", "true", 0, 0, 0, 0, NULL, "write density, velocity and the solid mask of the whole domain to fields.h5 (float64, with fields.xmf) at the end"},
    {"output", "snapshot_interval", SCENE_REAL, "s", "0", 0, INF, 0, 0, NULL, "simulated time between snapshots (snapshots/snap_NNNNNN.h5 and .xmf, and snapshots.xmf), rounded to whole step pairs, the first of the initial state; 0: none"},
    {"output", "snapshot_region", SCENE_CHOICE, "", "domain", 0, 0, 0, 0, "domain|central_plane|box", "cells a snapshot holds: the whole domain; the central vertical plane (x-z, at the cell y = floor(cells_y / 2): on the pipe's axis for an odd cells_y, half a cell beyond it for an even one), which the paper projects onto; or the box of snapshot_box_*"},
    {"output", "snapshot_box_x_min", SCENE_REAL, "m", "0", 0, INF, 0, 0, NULL, "snapshot_region = box: it holds the cells whose centres lie in [x_min, x_max]"},
    {"output", "snapshot_box_x_max", SCENE_REAL, "m", "0", 0, INF, 0, 0, NULL, "snapshot_region = box: upper end along x"},
    {"output", "snapshot_box_y_min", SCENE_REAL, "m", "0", 0, INF, 0, 0, NULL, "snapshot_region = box: lower end along y"},
    {"output", "snapshot_box_y_max", SCENE_REAL, "m", "0", 0, INF, 0, 0, NULL, "snapshot_region = box: upper end along y"},
    {"output", "snapshot_box_z_min", SCENE_REAL, "m", "0", 0, INF, 0, 0, NULL, "snapshot_region = box: lower end along z"},
    {"output", "snapshot_box_z_max", SCENE_REAL, "m", "0", 0, INF, 0, 0, NULL, "snapshot_region = box: upper end along z"},
    {"output", "snapshot_precision", SCENE_CHOICE, "", "float32", 0, 0, 0, 0, "float32|float64", "storage of a snapshot's density, pressure and velocity"},
    {"output", "mean_from", SCENE_REAL, "s", "-1", -INF, INF, 0, 0, NULL, "simulated time of the first sample of the time average in mean.h5 (per cell: mean and RMS velocity, <u'w'>, mean pressure; with mean.xmf), rounded up to a whole step pair, written at the end and with each checkpoint; negative: no average"},
    {"output", "mean_interval", SCENE_REAL, "s", "0", 0, INF, 0, 0, NULL, "with output.mean_from: simulated time between the average's samples, rounded to a whole step, then up to a whole step pair; 0: every step pair"},
    {"output", "snapshot_fields", SCENE_STRING, "", "pressure velocity solid grain_id", 0, 0, 0, 0, NULL, "what a snapshot holds, separated by spaces or commas: density (kg/m3), pressure (Pa above the reference density's), velocity (m/s), solid (0 fluid, 1 wall, 2 bed, 5 grain), grain_id (the id of the moving grain covering a cell, -1 none; only where the scene has moving grains)"},
};
const int sim_nkeys = (int)(sizeof sim_keys / sizeof sim_keys[0]);

static long even_up(long n) { return n + (n & 1); }

static void output_dir_from_scene(const scene_t *s, char *dir, size_t len) {
  const char *d = scene_string(s, "output.dir");
  if (strcmp(d, "auto") != 0) {
    snprintf(dir, len, "%s", d);
    return;
  }
  const char *name = scene_name(s), *slash = strrchr(name, '/');
  const char *base = slash ? slash + 1 : name, *dot = strrchr(base, '.');
  const int stem = dot && dot != base ? (int)(dot - base) : (int)strlen(base);
  snprintf(dir, len, "output/%.*s", stem, base);
}

static int read_grid(const scene_t *s, sim_options_t *o) {
  static const char *cells[3] = {"grid.cells_x", "grid.cells_y", "grid.cells_z"};
  static const char *per[3] = {"grid.periodic_x", "grid.periodic_y", "grid.periodic_z"};
  for (int a = 0; a < 3; ++a) {
    o->n[a] = (int)scene_int(s, cells[a]);
    o->periodic[a] = scene_bool(s, per[a]);
  }
  return SALTO_OK;
}

static double shortest_side(const sim_options_t *o, double dx) {
  double l = o->n[0];
  for (int a = 1; a < 3; ++a)
    l = fmin(l, o->n[a]);
  return l * dx;
}

static int read_units(const scene_t *s, sim_options_t *o) {
  const double dx = scene_real(s, "grid.dx"), dt = scene_real(s, "time.dt");
  double l_ref = scene_real(s, "flow.reference_length");
  if (l_ref == 0.0)
    l_ref = shortest_side(o, dx);
  units_derive(&o->units, dx, dt, scene_real(s, "fluid.density"), scene_real(s, "fluid.viscosity"),
               scene_real(s, "flow.reference_velocity"), l_ref);
  const units_t *u = &o->units;
  if (!(u->tau - 0.5 > TAU_MARGIN)) {
    /* tau - 1/2 = nu dt / (cs^2 dx^2): the message points at whichever of the
     * three the user set last (the command line, then the file), dt on a tie. */
    static const char *const sets_tau[3] = {"time.dt", "grid.dx", "fluid.viscosity"};
    const char *key = sets_tau[0];
    for (int k = 1; k < 3; ++k)
      if (scene_origin(s, sets_tau[k]) > scene_origin(s, key))
        key = sets_tau[k];
    const double nu = u->viscosity, nu_min = TAU_MARGIN * LB_CS2; /* lattice units */
    return scene_error(s, key,
                       "gives tau - 1/2 = %.3g (fluid.viscosity %g m2/s, grid.dx %g m, time.dt "
                       "%g s), not above %g: the lattice viscosity %.3g is not resolved; raise "
                       "time.dt above %.3g s or fluid.viscosity above %.3g m2/s, or refine grid.dx "
                       "below %.3g m",
                       u->tau - 0.5, nu, dx, dt, TAU_MARGIN, u->nu_lattice, nu_min * dx * dx / nu,
                       nu_min * dx * dx / dt, sqrt(nu * dt / nu_min));
  }
  const double max_mach = scene_real(s, "flow.max_mach");
  if (u->mach > max_mach)
    return scene_error(s, "time.dt",
                       "gives Mach %.3g for the reference velocity %g m/s (%.3g in lattice units), "
                       "above flow.max_mach = %g; lower dt below %.3g s",
                       u->mach, u->u_ref, u->u_ref_lattice, max_mach, dt * max_mach / u->mach);
  static const char *acc[3] = {"forcing.acceleration_x", "forcing.acceleration_y",
                               "forcing.acceleration_z"};
  for (int a = 0; a < 3; ++a)
    o->g_lattice[a] = units_acceleration_to_lattice(u, scene_real(s, acc[a]));
  return SALTO_OK;
}

/* A controller holding the flow rate along a periodic x (flow_control.h). */
static int read_flow_control(const scene_t *s, sim_options_t *o) {
  const double q = scene_real(s, "forcing.flow_rate");
  if (q == 0.0)
    return SALTO_OK;
  if (!o->periodic[0])
    return scene_error(s, "forcing.flow_rate", "a controlled flow rate needs grid.periodic_x = "
                       "true (an open conduit takes its flow rate from its inlet)");
  const units_t *u = &o->units;
  o->flow_rate_lattice = q * u->dt / (u->dx * u->dx * u->dx);
  o->control_steps = scene_real(s, "forcing.control_time") / u->dt;
  const long every = scene_int(s, "forcing.control_interval");
  o->control_interval = every + (every & 1);
  if (o->control_steps < 4.0 * o->control_interval)
    return scene_error(s, "forcing.control_time", "%g s is %.3g steps, under four of "
                       "forcing.control_interval (%ld): too few measurements to follow the flow",
                       scene_real(s, "forcing.control_time"), o->control_steps,
                       o->control_interval);
  return SALTO_OK;
}

static int read_steps(const scene_t *s, sim_options_t *o) {
  const double duration = scene_real(s, "time.duration");
  const double steps = ceil(duration / o->units.dt - 1e-9);
  /* Rounded up, a duration below one step would run a whole step pair: twice
   * or more the time asked for, which is a slip of units rather than a wish. */
  if (duration / o->units.dt < 1.0 - 1e-9)
    return scene_error(s, "time.duration", "%g s is shorter than one time step (time.dt = %g s)",
                       duration, o->units.dt);
  if (steps > 1e15)
    return scene_error(s, "time.duration", "gives %.3g steps, too many to count", steps);
  o->steps = even_up((long)steps);
  o->progress_interval = even_up(scene_int(s, "run.progress_interval"));
  o->check_interval = even_up(scene_int(s, "diagnostics.check_interval"));
  o->density_hold_interval = even_up(scene_int(s, "fluid.hold_density_interval"));
  return SALTO_OK;
}

/* The fluid density (kg/m3) of the scene a snapshot at path was written by. */
static int source_density(const scene_t *s, const char *path, double *density) {
  char *text = NULL;
  scene_t *from = NULL;
  int rc = io_snapshot_read_scene(path, &text);
  if (!rc)
    rc = scene_parse(path, text, strlen(text), sim_keys, sim_nkeys, &from);
  if (!rc)
    rc = scene_validate(from);
  if (!rc)
    *density = scene_real(from, "fluid.density");
  scene_free(&from);
  free(text);
  return rc ? scene_error(s, "initial.file", "%s: its scene attribute does not parse as a scene: "
                          "%s", path, err_message())
            : SALTO_OK;
}

/* initial.kind = field: what the file holds, checked against the grid. */
static int read_initial_field(const scene_t *s, sim_options_t *o) {
  initial_field_source_t *src = &o->init_source;
  const char *path = scene_string(s, "initial.file");
  struct stat st;
  if (strcmp(path, "none") == 0)
    return scene_error(s, "initial.kind", "field needs initial.file, the fields.h5 to start from");
  if (stat(path, &st) != 0)
    return scene_error(s, "initial.file", "%s: %s", path, strerror(errno));
  snprintf(src->path, sizeof src->path, "%s", path);
  io_snapshot_info_t *in = &src->info;
  if (io_snapshot_read_info(path, in))
    return scene_error(s, "initial.file", "%s", err_message());
  const unsigned needed = IO_DENSITY | IO_VELOCITY | IO_SOLID;
  const int cells = in->box.n[0] >= 1 && in->box.n[1] >= 1 && in->box.n[2] >= 1;
  if (strcmp(in->region, "domain") != 0 || (in->fields & needed) != needed || !cells ||
      !(in->dx > 0.0 && in->dt > 0.0))
    return scene_error(s, "initial.file", "%s is not a salto fields.h5: no whole domain's density, "
                       "velocity and solid (region '%s')", path, in->region);
  const double dx = o->units.dx, coarse = fmax(dx, in->dx);
  for (int a = 0; a < 3; ++a)
    if (fabs(in->box.n[a] * in->dx - o->n[a] * dx) > coarse * (1.0 - 1e-6))
      return scene_error(s, "initial.file", "%s holds a box of %g x %g x %g mm (%d x %d x %d cells "
                         "of %g mm), the grid is %g x %g x %g mm (%d x %d x %d cells of %g mm): they "
                         "must agree within a cell of the coarser", path,
                         in->box.n[0] * in->dx * 1e3, in->box.n[1] * in->dx * 1e3,
                         in->box.n[2] * in->dx * 1e3, in->box.n[0], in->box.n[1], in->box.n[2],
                         in->dx * 1e3, o->n[0] * dx * 1e3, o->n[1] * dx * 1e3, o->n[2] * dx * 1e3,
                         o->n[0], o->n[1], o->n[2], dx * 1e3);
  return source_density(s, path, &src->density);
}

static int read_initial(const scene_t *s, sim_options_t *o) {
  static const char *vel[3] = {"initial.velocity_x", "initial.velocity_y", "initial.velocity_z"};
  o->init = (sim_init_t)scene_choice(s, "initial.kind");
  for (int a = 0; a < 3; ++a)
    o->init_velocity[a] = units_velocity_to_lattice(&o->units, scene_real(s, vel[a]));
  o->init_amplitude = units_velocity_to_lattice(&o->units, scene_real(s, "initial.amplitude"));
  o->init_density = units_pressure_to_density(&o->units, scene_real(s, "initial.pressure"));
  if (!(o->init_density > 0.0))
    return scene_error(s, "initial.pressure", "gives a lattice density of %.6g: it must be above 0",
                       o->init_density);
  const int cubic = o->n[0] == o->n[1] && o->n[1] == o->n[2];
  const int all_periodic = o->periodic[0] && o->periodic[1] && o->periodic[2];
  if (o->init == INIT_TAYLOR_GREEN && !(cubic && all_periodic))
    return scene_error(s, "initial.kind", "taylor_green needs a cubic, fully periodic box "
                       "(grid is %d x %d x %d)", o->n[0], o->n[1], o->n[2]);
  return o->init == INIT_FIELD ? read_initial_field(s, o) : SALTO_OK;
}

/* Plane Poiseuille: walls on exactly one axis, the force along a periodic one. */
static int check_poiseuille(const scene_t *s, const sim_options_t *o) {
  int walls = 0, forced = 0;
  for (int a = 0; a < 3; ++a) {
    walls += !o->periodic[a];
    forced += o->g_lattice[a] != 0.0;
  }
  if (walls != 1)
    return scene_error(s, "diagnostics.reference",
                       "plane_poiseuille needs exactly one non-periodic axis (it has %d)", walls);
  for (int a = 0; a < 3; ++a)
    if (o->g_lattice[a] != 0.0 && !o->periodic[a])
      return scene_error(s, "diagnostics.reference",
                         "plane_poiseuille needs the acceleration parallel to the walls");
  if (forced != 1)
    return scene_error(s, "diagnostics.reference",
                       "plane_poiseuille needs an acceleration along one axis (it has %d)", forced);
  return SALTO_OK;
}

static geometry_box_t box_of(const sim_options_t *o) {
  geometry_box_t box = {.pipe_diameter = o->pipe_diameter};
  for (int a = 0; a < 3; ++a) {
    box.n[a] = o->n[a];
    box.periodic[a] = o->periodic[a];
  }
  return box;
}

static int read_pipe(const scene_t *s, sim_options_t *o) {
  const double dx = o->units.dx;
  o->pipe_diameter = scene_real(s, "pipe.diameter") / dx;
  if (o->pipe_diameter > fmin(o->n[1], o->n[2]) * (1.0 + 1e-9))
    return scene_error(s, "pipe.diameter", "%g mm is wider than the box (%g mm x %g mm)",
                       o->pipe_diameter * dx * 1e3, o->n[1] * dx * 1e3, o->n[2] * dx * 1e3);
  return SALTO_OK;
}

/* Adds one sphere to the options' list (the bed's or the obstacle). */
static int add_sphere(sim_options_t *o, const geometry_sphere_t *sp) {
  geometry_sphere_t *grown = realloc(o->spheres, ((size_t)o->nspheres + 1) * sizeof *grown);
  if (!grown)
    return err_set(SALTO_ERR_SYSTEM, "out of memory for the spheres");
  o->spheres = grown;
  o->spheres[o->nspheres++] = *sp;
  return SALTO_OK;
}

static int read_packed_bed(const scene_t *s, sim_options_t *o, int layers) {
  const double dx = o->units.dx, r = scene_real(s, "bed.sphere_radius") / dx;
  if (o->pipe_diameter <= 0)
    return scene_error(s, "bed.layers", "a packed bed lies on the floor of a pipe: give pipe.diameter");
  if (2.0 * r >= o->pipe_diameter)
    return scene_error(s, "bed.sphere_radius", "%g mm spheres do not fit in the %g mm pipe",
                       2e3 * r * dx, o->pipe_diameter * dx * 1e3);
  const geometry_bed_t bed = {.layers = layers, .radius = r,
                              .packing = scene_choice(s, "bed.packing") == 0 ? PACKING_HEXAGONAL
                                                                             : PACKING_SQUARE,
                              .jitter = scene_real(s, "bed.jitter") / dx,
                              .seed = (unsigned long)scene_int(s, "bed.seed")};
  const double top = geometry_packed_bed_top(&bed);
  if (top > o->pipe_diameter - 2.0 * r)
    return scene_error(s, "bed.layers", "%d layers of %g mm spheres reach %.3g mm above the invert, "
                       "leaving less than one sphere diameter free under the top of the %g mm pipe",
                       layers, 2e3 * r * dx, top * dx * 1e3, o->pipe_diameter * dx * 1e3);
  const geometry_box_t box = box_of(o);
  CHECK(geometry_pack_bed(&box, &bed, &o->spheres, &o->nspheres));
  o->bed_top = top;
  o->bed_period = 2.0 * r;
  return SALTO_OK;
}

static int read_bed_file(const scene_t *s, sim_options_t *o, const char *path) {
  const double dx = o->units.dx;
  if (scene_int(s, "bed.layers") > 0)
    return scene_error(s, "bed.file", "give either bed.layers (a packing) or bed.file, not both");
  const geometry_box_t box = box_of(o);
  CHECK(geometry_read_spheres(path, dx, &box, &o->spheres, &o->nspheres));
  const double invert = o->pipe_diameter > 0 ? 0.5 * (o->n[2] - o->pipe_diameter) : 0.0;
  o->bed_top = geometry_spheres_top(o->spheres, o->nspheres, invert);
  return SALTO_OK;
}

/* The bed shear's window along x, in cells [shear_lo, shear_hi): the whole
 * bed periods from bed.shear_from that fit before bed.shear_to. By default
 * three bed periods (three grain diameters without a period) in from each end
 * of an open conduit, since the inflow enters over the bed's cut end and
 * disturbs about that much of it (docs/conduit.md); at most a quarter of the
 * length; all of a periodic one. */
static int read_shear_window(const scene_t *s, sim_options_t *o) {
  if (o->nspheres == 0)
    return SALTO_OK;
  const double dx = o->units.dx, P = o->bed_period, N = o->n[0];
  const double from = scene_real(s, "bed.shear_from") / dx, to = scene_real(s, "bed.shear_to") / dx;
  double cut = o->periodic[0] ? 0.0 : 3.0 * (P > 0 ? P : o->grain_diameter / dx);
  if (cut > N / 4.0)
    cut = P > 0 && P <= N / 4.0 ? floor(N / 4.0 / P + 1e-9) * P : floor(N / 4.0);
  const double lo = from > 0 ? from : cut, end = to > 0 ? to : N - cut;
  if (lo >= N)
    return scene_error(s, "bed.shear_from", "%g mm is beyond the %g mm domain", 1e3 * lo * dx,
                       1e3 * N * dx);
  if (end > N)
    return scene_error(s, "bed.shear_to", "%g mm is beyond the %g mm domain", 1e3 * end * dx,
                       1e3 * N * dx);
  const double least = P > 0 ? P : 1.0;
  if (end - lo < least - 1e-9 && (from > 0 || to > 0))
    return scene_error(s, to > 0 ? "bed.shear_to" : "bed.shear_from",
                       "the bed shear's window %g-%g mm holds no whole bed period (%g mm)",
                       1e3 * lo * dx, 1e3 * end * dx, 1e3 * least * dx);
  if (end - lo < 1.0) { /* a box shorter than its margins: all of it */
    o->shear_lo = 0;
    o->shear_hi = o->n[0];
    return SALTO_OK;
  }
  /* A period of a whole number of cells divides exactly, whatever its rounding. */
  const int periods = P > 0 ? (int)floor((end - lo) / P + 1e-9) : 0;
  o->shear_lo = (int)lround(lo);
  o->shear_hi = (int)lround(periods > 0 ? lo + periods * P : end);
  return SALTO_OK;
}

static int read_bed(const scene_t *s, sim_options_t *o) {
  const char *file = scene_string(s, "bed.file");
  const int layers = (int)scene_int(s, "bed.layers");
  if (strcmp(file, "none") != 0)
    CHECK(read_bed_file(s, o, file));
  else if (layers > 0)
    CHECK(read_packed_bed(s, o, layers));
  const double dx = o->units.dx, r = scene_real(s, "obstacle.radius") / dx;
  if (r > 0) {
    static const char *c[3] = {"obstacle.center_x", "obstacle.center_y", "obstacle.center_z"};
    geometry_sphere_t sp = {.r = r};
    for (int a = 0; a < 3; ++a)
      sp.c[a] = scene_real(s, c[a]) / dx;
    CHECK(add_sphere(o, &sp));
  }
  o->wall = scene_choice(s, "walls.scheme") ? WALL_BOUZIDI : WALL_HALFWAY;
  return SALTO_OK;
}

/* The inlet table in lattice units: the profile on the inlet plane carrying
 * the flow rate q (the profile's own, or the scene's target), within
 * flow.max_mach. */
static int inlet_table(const scene_t *s, sim_options_t *o, const profile_t *p, double q) {
  const units_t *u = &o->units;
  const geometry_box_t box = box_of(o);
  geometry_t *geo = NULL;
  CHECK(geometry_create(&box, o->spheres, o->nspheres, &geo));
  o->inlet_u = malloc((size_t)o->n[1] * o->n[2] * sizeof *o->inlet_u);
  if (!o->inlet_u) {
    geometry_free(&geo);
    return err_set(SALTO_ERR_SYSTEM, "out of memory for the inlet");
  }
  const profile_plane_t plane = {.ny = o->n[1], .nz = o->n[2], .dx_m = u->dx,
                                 .invert = 0.5 * (o->n[2] - o->pipe_diameter),
                                 .kind = geometry_cell, .ctx = geo};
  profile_inlet_plane(p, &plane, q, o->inlet_u);
  geometry_free(&geo);
  double umax = 0.0;
  for (size_t k = 0; k < (size_t)o->n[1] * o->n[2]; ++k) {
    umax = fmax(umax, o->inlet_u[k]);
    o->inlet_u[k] = units_velocity_to_lattice(u, o->inlet_u[k]);
  }
  const double mach = units_velocity_to_lattice(u, umax) / sqrt(LB_CS2);
  const double limit = scene_real(s, "flow.max_mach");
  const char *key = scene_real(s, "inlet.flow_rate") > 0 ? "inlet.flow_rate" : "inlet.profile";
  if (mach > limit)
    return scene_error(s, key, "gives an inlet velocity up to %.3g m/s, Mach %.3g, above "
                       "flow.max_mach = %g; lower time.dt", umax, mach, limit);
  return SALTO_OK;
}

/* A uniform stream over the whole inlet plane of a box without a pipe. */
static int uniform_inlet(const scene_t *s, sim_options_t *o, double v) {
  if (o->periodic[0])
    return scene_error(s, "inlet.velocity", "an inlet needs grid.periodic_x = false");
  if (o->pipe_diameter > 0)
    return scene_error(s, "inlet.velocity", "a pipe's inlet takes a profile (inlet.profile)");
  const size_t cells = (size_t)o->n[1] * o->n[2];
  if (!(o->inlet_u = malloc(cells * sizeof *o->inlet_u)))
    return err_set(SALTO_ERR_SYSTEM, "out of memory for the inlet");
  for (size_t k = 0; k < cells; ++k)
    o->inlet_u[k] = units_velocity_to_lattice(&o->units, v);
  o->inlet_flow_rate = v * cells * o->units.dx * o->units.dx;
  o->inlet_ramp_steps = lround(scene_real(s, "inlet.ramp_time") / o->units.dt);
  o->inlet_kind = (boundary_inlet_t)scene_choice(s, "inlet.kind");
  const double mach = units_velocity_to_lattice(&o->units, v) / sqrt(LB_CS2);
  if (mach > scene_real(s, "flow.max_mach"))
    return scene_error(s, "inlet.velocity", "is Mach %.3g, above flow.max_mach = %g; lower "
                       "time.dt", mach, scene_real(s, "flow.max_mach"));
  return SALTO_OK;
}

static int read_inlet(const scene_t *s, sim_options_t *o) {
  const char *path = scene_string(s, "inlet.profile");
  const double v = scene_real(s, "inlet.velocity");
  if (v > 0 && strcmp(path, "none") != 0)
    return scene_error(s, "inlet.velocity", "give either inlet.profile or inlet.velocity, not both");
  if (v > 0)
    return uniform_inlet(s, o, v);
  if (strcmp(path, "none") == 0)
    return SALTO_OK;
  if (o->periodic[0])
    return scene_error(s, "inlet.profile", "an inlet needs grid.periodic_x = false");
  if (o->pipe_diameter <= 0)
    return scene_error(s, "inlet.profile", "needs pipe.diameter (heights are above the pipe's invert)");
  profile_t *p = NULL;
  CHECK(profile_load(path, &p));
  const double dx = o->units.dx, D = o->pipe_diameter * dx, bed = o->bed_top * dx;
  int rc = profile_check_covers(p, bed, D, "inlet.profile");
  if (!rc) {
    const double q = profile_flow_rate(p, D, bed, 4000), target = scene_real(s, "inlet.flow_rate");
    if (!(q > 0))
      rc = scene_error(s, "inlet.profile", "%s carries no flow over the free cross-section", path);
    o->inlet_flow_rate = target > 0 ? target : q;
  }
  if (!rc)
    rc = inlet_table(s, o, p, o->inlet_flow_rate);
  profile_free(&p);
  o->inlet_ramp_steps = lround(scene_real(s, "inlet.ramp_time") / o->units.dt);
  o->inlet_kind = (boundary_inlet_t)scene_choice(s, "inlet.kind");
  return rc;
}

static int read_outlet(const scene_t *s, sim_options_t *o) {
  const int kind = scene_choice(s, "outlet.kind");
  if (kind == 0)
    return SALTO_OK;
  if (o->periodic[0])
    return scene_error(s, "outlet.kind", "an outlet needs grid.periodic_x = false");
  o->open_outlet = 1;
  o->outlet = (boundary_outlet_t)(kind - 1);
  return SALTO_OK;
}

static int read_conduit(const scene_t *s, sim_options_t *o) {
  CHECK(read_pipe(s, o));
  CHECK(read_bed(s, o));
  CHECK(read_inlet(s, o));
  CHECK(read_outlet(s, o));
  o->grain_density = scene_real(s, "grains.density");
  o->grain_diameter = scene_real(s, "grains.diameter");
  o->measured_hop_height = scene_real(s, "grains.measured_hop_height");
  CHECK(read_shear_window(s, o));
  return sim_read_grains(s, o);
}

/* Hagen-Poiseuille: a pipe without spheres, periodic along x, driven along x. */
static int check_hagen_poiseuille(const scene_t *s, const sim_options_t *o) {
  if (o->pipe_diameter <= 0 || o->nspheres > 0)
    return scene_error(s, "diagnostics.reference", "hagen_poiseuille needs a pipe (pipe.diameter) "
                       "and no bed or obstacle");
  if (!o->periodic[0] || o->g_lattice[0] == 0.0 || o->g_lattice[1] != 0.0 || o->g_lattice[2] != 0.0)
    return scene_error(s, "diagnostics.reference", "hagen_poiseuille needs grid.periodic_x = true "
                       "and an acceleration along x only");
  return SALTO_OK;
}

static int read_diagnostics(const scene_t *s, sim_options_t *o) {
  o->reference = (sim_reference_t)scene_choice(s, "diagnostics.reference");
  if (o->reference == REF_PLANE_POISEUILLE)
    CHECK(check_poiseuille(s, o));
  if (o->reference == REF_HAGEN_POISEUILLE)
    CHECK(check_hagen_poiseuille(s, o));
  if (o->reference == REF_TAYLOR_GREEN && o->init != INIT_TAYLOR_GREEN)
    return scene_error(s, "diagnostics.reference", "taylor_green needs initial.kind = taylor_green");
  return SALTO_OK;
}

/* The fields a snapshot holds, from a list of names. */
static int read_snapshot_fields(const scene_t *s, unsigned *fields) {
  static const struct { const char *name; unsigned bit; } names[] = {
      {"density", IO_DENSITY}, {"pressure", IO_PRESSURE}, {"velocity", IO_VELOCITY},
      {"solid", IO_SOLID}, {"grain_id", IO_GRAIN_ID}};
  const char *key = "output.snapshot_fields", *p = scene_string(s, key);
  *fields = 0;
  while (*(p += strspn(p, " ,\t"))) {
    const int len = (int)strcspn(p, " ,\t");
    unsigned bit = 0;
    for (size_t k = 0; k < sizeof names / sizeof names[0]; ++k)
      if ((int)strlen(names[k].name) == len && strncmp(p, names[k].name, (size_t)len) == 0)
        bit = names[k].bit;
    if (!bit)
      return scene_error(s, key, "'%.*s' is not a field: density, pressure, velocity, solid or "
                         "grain_id", len, p);
    *fields |= bit;
    p += len;
  }
  return *fields ? SALTO_OK : scene_error(s, key, "names no field");
}

/* The box of snapshot_region = box: the cells whose centres lie in it. */
static int read_snapshot_box(const scene_t *s, sim_options_t *o, io_box_t *box) {
  static const char *lo_key[3] = {"output.snapshot_box_x_min", "output.snapshot_box_y_min",
                                  "output.snapshot_box_z_min"};
  static const char *hi_key[3] = {"output.snapshot_box_x_max", "output.snapshot_box_y_max",
                                  "output.snapshot_box_z_max"};
  const double dx = o->units.dx;
  for (int a = 0; a < 3; ++a) {
    const double lo = scene_real(s, lo_key[a]) / dx, hi = scene_real(s, hi_key[a]) / dx;
    if (hi > o->n[a] * (1.0 + 1e-9))
      return scene_error(s, hi_key[a], "%g mm is beyond the domain's %g mm", hi * dx * 1e3,
                         o->n[a] * dx * 1e3);
    const int first = (int)ceil(lo - 0.5 - 1e-9), last = (int)floor(hi - 0.5 + 1e-9);
    if (hi <= lo || last < first)
      return scene_error(s, hi_key[a], "the box [%g, %g] mm holds no cell centre along %c "
                         "(cells are %g mm)", lo * dx * 1e3, hi * dx * 1e3, "xyz"[a], dx * 1e3);
    box->lo[a] = first;
    box->n[a] = last - first + 1;
  }
  return SALTO_OK;
}

static int read_snapshots(const scene_t *s, sim_options_t *o) {
  snapshot_options_t *p = &o->snapshots;
  CHECK(read_snapshot_fields(s, &p->fields));
  p->float64 = scene_choice(s, "output.snapshot_precision") == 1;
  const int region = scene_choice(s, "output.snapshot_region");
  static const char *regions[3] = {"domain", "central_plane", "box"};
  snprintf(p->region, sizeof p->region, "%s", regions[region]);
  for (int a = 0; a < 3; ++a) {
    p->box.lo[a] = 0;
    p->box.n[a] = o->n[a];
  }
  if (region == 1) {
    p->box.lo[1] = o->n[1] / 2;
    p->box.n[1] = 1;
  } else if (region == 2)
    CHECK(read_snapshot_box(s, o, &p->box));
  const double every = scene_real(s, "output.snapshot_interval") / o->units.dt;
  if (every > 1e15)
    return scene_error(s, "output.snapshot_interval", "gives %.3g steps, too many to count", every);
  p->interval = every > 0 ? even_up(every < 2 ? 2 : lround(every)) : 0;
  return SALTO_OK;
}

/* The time average's cadence: a first sample within the run and a second
 * one, for an average of one sample is none. */
static int read_mean(const scene_t *s, sim_options_t *o) {
  mean_options_t *m = &o->mean;
  const double from = scene_real(s, "output.mean_from"), dt = o->units.dt;
  const double every = scene_real(s, "output.mean_interval") / dt;
  m->from = -1;
  m->interval = 0;
  if (from < 0)
    return every == 0
               ? SALTO_OK
               : scene_error(s, "output.mean_interval", "is set, but output.mean_from is not: no "
                             "average to sample");
  if (from / dt > (double)o->steps * (1.0 + 1e-9))
    return scene_error(s, "output.mean_from", "%g s is beyond the run's end at %g s "
                       "(time.duration): no sample", from, o->steps * dt);
  if (every > 1e15)
    return scene_error(s, "output.mean_interval", "gives %.3g steps, too many to count", every);
  m->from = even_up((long)ceil(from / dt - 1e-9));
  m->interval = every > 0 ? even_up(every < 2 ? 2 : lround(every)) : 2;
  if (m->from + m->interval > o->steps)
    return scene_error(s, "output.mean_interval", "gives %ld steps (%g s) between samples, and the "
                       "run ends %ld steps after the first at %g s: one sample, no average",
                       m->interval, m->interval * dt, o->steps - m->from, m->from * dt);
  return SALTO_OK;
}

/* Keys that say how long and how a run goes, not what it computes: a
 * checkpoint may be continued with other values of these. */
static int run_length_key(const char *section, const char *line) {
  return strcmp(section, "run") == 0 || strcmp(section, "output") == 0 ||
         (strcmp(section, "time") == 0 && strncmp(line, "duration ", 9) == 0) ||
         (strcmp(section, "diagnostics") == 0 && strncmp(line, "check_interval ", 15) == 0);
}

/* The resolved scene as scene_write() puts it, into a malloc'ed string. */
static int resolved_text(const scene_t *s, char **out, size_t *len) {
  *out = NULL;
  FILE *f = open_memstream(out, len);
  if (!f)
    return err_set(SALTO_ERR_SYSTEM, "out of memory for the resolved scene");
  const int rc = scene_write(s, f);
  fclose(f);
  if (rc) {
    free(*out);
    *out = NULL;
  }
  return rc;
}

/* The resolved scene's `section.key = value` lines that define the physics. */
static int fingerprint(const scene_t *s, char **out) {
  char *text = NULL;
  size_t len = 0;
  CHECK(resolved_text(s, &text, &len));
  size_t lines = 1;
  for (size_t k = 0; k < len; ++k)
    lines += text[k] == '\n';
  char *fp = malloc(len + lines * 64 + 1); /* each line gains "section." */
  if (!fp) {
    free(text);
    return err_set(SALTO_ERR_SYSTEM, "out of memory for the scene's fingerprint");
  }
  char section[64] = "", *w = fp;
  for (char *line = strtok(text, "\n"); line; line = strtok(NULL, "\n")) {
    if (line[0] == '[')
      snprintf(section, sizeof section, "%.*s", (int)strcspn(line + 1, "]"), line + 1);
    else if (line[0] != '#' && line[0] != '\0' && !run_length_key(section, line))
      w += sprintf(w, "%s.%s\n", section, line);
  }
  *w = '\0';
  free(text);
  *out = fp;
  return SALTO_OK;
}

static const char *const input_keys[3] = {"inlet.profile", "bed.file", "grains.file"};

/* The input file of input_keys[k] the run reads ("none": none); grains.file
 * only with grains.source = file. */
static const char *input_file(const scene_t *s, int k) {
  if (k == 2 && scene_choice(s, "grains.source") != 2)
    return "none";
  return scene_string(s, input_keys[k]);
}

/* Appends to the fingerprint a line `key.content = sum path` per input file,
 * so that a checkpoint is not continued with a file changed under its name. */
static int fingerprint_inputs(const scene_t *s, char **fp) {
  for (int k = 0; k < 3; ++k) {
    const char *path = input_file(s, k);
    if (strcmp(path, "none") == 0)
      continue;
    uint64_t sum;
    CHECK(io_file_hash(path, &sum));
    const size_t had = strlen(*fp), add = strlen(input_keys[k]) + strlen(path) + 40;
    char *grown = realloc(*fp, had + add);
    if (!grown)
      return err_set(SALTO_ERR_SYSTEM, "out of memory for the scene's fingerprint");
    snprintf(grown + had, add, "%s.content = %016" PRIx64 " %s\n", input_keys[k], sum, path);
    *fp = grown;
  }
  return SALTO_OK;
}

int sim_options_from_scene(const scene_t *s, sim_options_t *o) {
  memset(o, 0, sizeof *o);
  int rc = read_grid(s, o);
  if (!rc) rc = read_units(s, o);
  if (!rc) rc = read_steps(s, o);
  if (!rc) rc = read_initial(s, o);
  if (!rc) rc = read_conduit(s, o);
  if (!rc) rc = read_flow_control(s, o);
  if (!rc) rc = read_diagnostics(s, o);
  if (rc) {
    sim_options_free(o);
    return rc;
  }
  o->collide_kind = scene_choice(s, "collision.operator");
  o->magic = scene_real(s, "collision.magic");
  if (o->collide_kind == COLLIDE_TRT && o->magic <= 0.0) {
    sim_options_free(o);
    return scene_error(s, "collision.magic", "TRT needs a magic parameter above 0 (3/16 is usual)");
  }
  o->smagorinsky = scene_real(s, "collision.smagorinsky");
  const int rc_guard = sim_check_stability(s, o);
  if (rc_guard) {
    sim_options_free(o);
    return rc_guard;
  }
  output_dir_from_scene(s, o->output_dir, sizeof o->output_dir);
  o->write_fields = scene_bool(s, "output.fields");
  o->overwrite = scene_bool(s, "output.overwrite");
  const long every = scene_int(s, "output.checkpoint_interval"), check = o->check_interval;
  o->checkpoint_interval = (every + check - 1) / check * check;
  size_t len = 0;
  rc = read_snapshots(s, o);
  if (!rc)
    rc = read_mean(s, o);
  if (!rc)
    rc = resolved_text(s, &o->scene_text, &len);
  if (!rc)
    rc = fingerprint(s, &o->fingerprint);
  if (!rc)
    rc = fingerprint_inputs(s, &o->fingerprint);
  if (rc)
    sim_options_free(o);
  return rc;
}

void sim_options_free(sim_options_t *o) {
  free(o->grains);
  free(o->grain_lines);
  o->grains = NULL;
  o->grain_lines = NULL;
  o->ngrains = 0;
  free(o->spheres);
  free(o->inlet_u);
  free(o->fingerprint);
  free(o->scene_text);
  o->fingerprint = NULL;
  o->scene_text = NULL;
  o->spheres = NULL;
  o->inlet_u = NULL;
  o->nspheres = 0;
}

void sim_options_print(const sim_options_t *o, MPI_Comm comm) {
  int rank = 0;
  MPI_Comm_rank(comm, &rank);
  if (rank != 0)
    return;
  const units_t *u = &o->units;
  printf("grid        %d x %d x %d cells, dx = %.6g m, periodic %c%c%c\n", o->n[0], o->n[1],
         o->n[2], u->dx, o->periodic[0] ? 'x' : '-', o->periodic[1] ? 'y' : '-',
         o->periodic[2] ? 'z' : '-');
  printf("time        dt = %.6g s, %ld steps (%.6g s)\n", u->dt, o->steps, o->steps * u->dt);
  printf("lattice     tau = %.6f, nu = %.6g, u_ref = %.4g, Mach = %.4f\n", u->tau, u->nu_lattice,
         u->u_ref_lattice, u->mach);
  printf("flow        Re = %.6g (u_ref = %g m/s, l_ref = %g m, viscosity %g m2/s)\n", u->reynolds,
         u->u_ref, u->l_ref, u->viscosity);
  if (o->stability_map_missing)
    printf("stability   the default map input/stability_map.csv is not here: not checked\n");
  else if (isfinite(o->stability_limit))
    printf("stability   grid Reynolds number %.4g; the measured stable limit %.4g (Smagorinsky C = "
           "%g in the map, %s)%s\n", o->grid_reynolds, o->stability_limit, o->stability_map_c,
           o->stability_case, o->grid_reynolds > o->stability_limit ? ": ABOVE IT, forced" : "");
  printf("output      %s\n", o->output_dir);
  const snapshot_options_t *p = &o->snapshots;
  if (p->interval > 0)
    printf("snapshots   every %ld steps (%.6g s), %s: %d x %d x %d cells from (%d, %d, %d), %s\n",
           p->interval, p->interval * u->dt, p->region, p->box.n[0], p->box.n[1], p->box.n[2],
           p->box.lo[0], p->box.lo[1], p->box.lo[2], p->float64 ? "float64" : "float32");
  if (o->mean.from >= 0)
    printf("mean        from step %ld (%.6g s), every %ld steps (%.6g s), into mean.h5\n",
           o->mean.from, o->mean.from * u->dt, o->mean.interval, o->mean.interval * u->dt);
  fflush(stdout);
}
