/* collide: collision operators on one cell's populations, inlined into the
 * streaming kernels so that the bulk update stays one branch-free loop.
 *
 * BGK (the paper's Eqs. 1-3) with Guo, Zheng and Shi (2002) forcing: the body
 * force density is F = rho g for a body acceleration g, the velocity is
 * u = (sum f c + F/2) / rho, and the source term is
 * S_i = (1 - omega/2) w_i [3 (c_i - u) + 9 (c_i . u) c_i] . F. Lattice units.
 *
 * Every operator below shares that equilibrium, that velocity and that source
 * (split differently between its relaxation rates), so each gains exactly F
 * of momentum per step and each has the BGK equilibrium as its fixed point:
 *   TRT          two relaxation times (Ginzburg), collide_trt
 *   MRT          the D3Q19 multiple-relaxation-time scheme of d'Humieres et
 *                al. (2002), its odd rates tied to the viscosity as TRT's,
 *                collide_mrt
 *   regularized  BGK on the Hermite-projected populations (Latt and Chopard
 *                2006), collide_regularized
 * With les = 1 each one replaces the rate of its viscous (shear) part by the
 * Smagorinsky rate of collide_les_omega. The odd rates tied to it through the
 * magic parameter (TRT's omega-, MRT's s_q and s_m when tied) follow it, so
 * that Lambda stays what the caller set; every other rate is unchanged. */
#ifndef SALTO_COLLIDE_H
#define SALTO_COLLIDE_H

#include <math.h>

#include "lattice.h"

typedef enum {
  COLLIDE_BGK = 0,
  COLLIDE_TRT,
  COLLIDE_MRT,
  COLLIDE_REGULARIZED,
  COLLIDE_NKINDS
} collide_kind_t;

typedef struct {
  collide_kind_t kind;
  double omega;       /* 1 / tau of the molecular viscosity */
  double smagorinsky; /* Smagorinsky constant C (0: no subgrid model) */
  double g[3];        /* body acceleration, lattice units */
  /* TRT and MRT: the "magic" parameter Lambda = (1/omega+ - 1/2)(1/omega- -
   * 1/2), which fixes the rate omega- of the odd (antisymmetric) part from
   * omega+ = omega. It has no default: the caller sets it. 3/16 is the usual
   * choice (halfway bounce-back then puts the wall exactly halfway for
   * Poiseuille flow, whatever the viscosity); 1/4 is the most stable, 1/12
   * cancels the third-order advection error and 1/6 the fourth-order
   * diffusion error (Ginzburg, Verhaeghe and d'Humieres 2008, Commun.
   * Comput. Phys. 3:427). TRT needs it > 0; for MRT it sets s_q = s_m, and 0
   * selects the paper's fixed s_q = 1.2, s_m = 1.98 instead (see
   * collide_mrt_rates_t). Unused by BGK and the regularized operator. */
  double trt_magic;
} collide_params_t;

/* The D3Q19 direction pairs (i, opp(i)), i odd: what TRT splits into its
 * symmetric and antisymmetric halves. */
#define COLLIDE_FOR_EACH_PAIR(X) \
  X(1, 2) X(3, 4) X(5, 6) X(7, 8) X(9, 10) X(11, 12) X(13, 14) X(15, 16) X(17, 18)


/* The relaxation rates of the non-conserved, non-viscous moments (the names
 * of d'Humieres et al. 2002): s_e of the energy e (it sets the bulk
 * viscosity, (2/9)(1/s_e - 1/2)), s_eps of its square epsilon, s_pi of pi_xx
 * and pi_ww, which are all even in c, and s_q of the energy fluxes q and s_m
 * of the third-order m, which are odd. The shear moments p_xx, p_ww, p_xy,
 * p_yz, p_xz relax at omega (the viscosity).
 *
 * magic > 0 ties the odd rates to the shear rate as TRT ties omega- to
 * omega+: s_q = s_m = omega- of Lambda = magic, i.e. 8 (2 - s_nu) / (8 - s_nu)
 * at Lambda = 3/16 (Ginzburg and d'Humieres 2003, Phys. Rev. E 68:066614;
 * Pan, Luo and Miller 2006, Comput. Fluids 35:898). With fixed s_q, s_m the
 * halfway bounce-back wall moves with the viscosity: in a channel of 32
 * cells the paper's s_q = 1.2, s_m = 1.98 give a 1.2e-3 L2 error at tau 0.8
 * (second order, larger than BGK's 7e-4), and a Taylor-Green decay 1-2% off
 * at 32^3 for tau 0.65-0.8; tied at 3/16 the channel error is 8e-9 (an
 * O(Ma^2) remainder of the even ghost rates) and the decay 0.2-0.3% off.
 * magic = 0 uses s_q and s_m as given. */
typedef struct {
  double s_e, s_eps, s_pi; /* even */
  double s_q, s_m;         /* odd, when magic == 0 */
  double magic;            /* > 0: s_q = s_m from s_nu through Lambda = magic */
} collide_mrt_rates_t;

/* The set that d'Humieres et al. (2002) give for D3Q19 from their linear
 * stability analysis: s_e 1.19, s_eps = s_pi 1.4, s_q 1.2, s_m 1.98. */
static const collide_mrt_rates_t collide_mrt_dhumieres = {
    .s_e = 1.19, .s_eps = 1.4, .s_pi = 1.4, .s_q = 1.2, .s_m = 1.98, .magic = 0.0};


#define K(x) ((CT)(x))

#define CT double
#define CT_FN(name) name
#define CT_SQRT sqrt
#include "collide_ops.h"
#undef CT
#undef CT_FN
#undef CT_SQRT

#define CT float
#define CT_FN(name) name##_f
#define CT_SQRT sqrtf
#include "collide_ops.h"
#undef CT
#undef CT_FN
#undef CT_SQRT

#undef K

/* The operator a sweep over lb_real_t populations calls: float arithmetic for
 * float storage. */
#ifdef SALTO_FLOAT32
#define COLLIDE_REAL(name) name##_f
#else
#define COLLIDE_REAL(name) name
#endif

#endif
