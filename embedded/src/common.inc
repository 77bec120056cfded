/* Shared helpers for one scalar type (included by each law's .c file once per precision, with
 * CATS_EMB_REAL and CATS_EMB_SUFFIX set). Static, so each file has its own copy. */
/* (the .c file includes cats_embedded.h first: the header sets and clears CATS_EMB_REAL itself) */

#define R CATS_EMB_REAL
#define N CATS_EMB_NAME

/* The libm functions the laws need, through the compiler's builtins: with GCC and clang these
 * need no header and no errno (sqrt becomes one instruction where the FPU has it). Define
 * CATS_EMB_USER_MATH and the ce_* macros yourself for another compiler. */
#ifndef CATS_EMB_USER_MATH
#if defined(__GNUC__) || defined(__clang__)
#define CE_SQRT_d __builtin_sqrt
#define CE_EXP_d __builtin_exp
#define CE_EXPM1_d __builtin_expm1
#define CE_SIN_d __builtin_sin
#define CE_COS_d __builtin_cos
#define CE_INF_d __builtin_inf()
#define CE_SQRT_f __builtin_sqrtf
#define CE_EXP_f __builtin_expf
#define CE_EXPM1_f __builtin_expm1f
#define CE_SIN_f __builtin_sinf
#define CE_COS_f __builtin_cosf
#define CE_INF_f __builtin_inff()
#else
#include <math.h>
#define CE_SQRT_d sqrt
#define CE_EXP_d exp
#define CE_EXPM1_d expm1
#define CE_SIN_d sin
#define CE_COS_d cos
#define CE_INF_d HUGE_VAL
#define CE_SQRT_f sqrtf
#define CE_EXP_f expf
#define CE_EXPM1_f expm1f
#define CE_SIN_f sinf
#define CE_COS_f cosf
#define CE_INF_f HUGE_VALF
#endif
#endif
#define CE_SQRT CATS_EMB_CAT(CE_SQRT, CATS_EMB_SUFFIX)
#define CE_EXP CATS_EMB_CAT(CE_EXP, CATS_EMB_SUFFIX)
#define CE_EXPM1 CATS_EMB_CAT(CE_EXPM1, CATS_EMB_SUFFIX)
#define CE_SIN CATS_EMB_CAT(CE_SIN, CATS_EMB_SUFFIX)
#define CE_COS CATS_EMB_CAT(CE_COS, CATS_EMB_SUFFIX)
#define CE_INF CATS_EMB_CAT(CE_INF, CATS_EMB_SUFFIX)

/* Not NaN and not ±inf (x − x is NaN exactly then; no -ffast-math, which would break it). */
static inline int N(ce_finite)(R x) { return x - x == x - x; }

/* std::clamp's order of comparisons, so that NaN passes through as it does in C++. */
static inline R N(ce_clamp)(R v, R lo, R hi) { return v < lo ? lo : (hi < v ? hi : v); }

/* cats::limit_command */
static inline R N(ce_limit)(R u, R limit) { return u > limit ? limit : (u < -limit ? -limit : u); }

static inline R N(ce_abs)(R x) { return x < 0 ? -x : x; }

/* v within [lo, hi], where NaN never is */
static inline int N(ce_within)(R v, R lo, R hi) { return v >= lo && v <= hi; }

static inline int N(ce_range_ok)(const N(cats_measurement_range) * g) {
  return g->x_min_m < g->x_max_m && g->v_max_mps > 0 && g->p_min_pa < g->p_max_pa;
}

static inline void N(ce_default_range)(N(cats_measurement_range) * g) {
  /* Ours: wide plausibility limits for the paper's machine (±1 m stroke, 1 m/s, -10 to 1000 bar). */
  g->x_min_m = (R)-1.0;
  g->x_max_m = (R)1.0;
  g->v_max_mps = (R)1.0;
  g->p_min_pa = (R)-1e6;
  g->p_max_pa = (R)1e8;
}

#define CE_CHECK(cond, name)       \
  do {                             \
    if (!(cond)) {                 \
      if (bad_param) *bad_param = name; \
      return CATS_ERR_PARAM;       \
    }                              \
  } while (0)

/* A sample rejected: the faults word and count, the last command held. */
#define CE_REJECT(c, bits)  \
  do {                      \
    (c)->faults |= (bits);  \
    (c)->fault_count += 1u; \
    return (c)->u_last_v;   \
  } while (0)
