/* cats_embedded: the sampled controllers of cats (PID, dobapc, ADRC) as a C library for PLCs,
 * drives and embedded targets (docs/embedded.md).
 *
 * C99, freestanding: no heap, no I/O, no errno, no library calls but sqrt, exp, expm1, sin and
 * cos (through the compiler's builtins; sqrt in every step of dobapc, the others only in init).
 * Every function exists for double (suffix _d) and for float (suffix _f): this header declares
 * both by including cats_embedded_api.inc twice with CATS_EMB_REAL set to the scalar type.
 *
 * Call sequence, every sample period Ts (params.sample_period_s):
 *   cats_pid_params_d p; cats_pid_default_params_d(&p);   ... set the gains ...
 *   cats_pid_d c; if (cats_pid_init_d(&c, &p, &bad) != CATS_OK) ... bad names the parameter ...
 *   cats_pid_start_d(&c, u_now, &y, &r);        optional, bumpless: the next step gives u_now
 *   each Ts:  u = cats_pid_step_d(&c, &y, &r);  c.faults != 0: a sample was rejected, u held
 * The step returns the limited command (V, within ±command_limit_v) and advances the memory. A
 * measurement that is not finite or outside params.range is not used: the step returns the last
 * command and sets a bit in faults (sticky until reset; fault_count counts such samples).
 *
 * The *_command / *_advance / *_update functions are the control laws themselves, on a memory
 * the caller owns: the cats simulator's sampled mode calls them, so that cats and a target run
 * one implementation of each law. */
#ifndef CATS_EMBEDDED_H
#define CATS_EMBEDDED_H

#ifdef __cplusplus
extern "C" {
#endif

typedef enum cats_status {
  CATS_OK = 0,
  CATS_ERR_NULL = 1,     /* a pointer argument is null */
  CATS_ERR_PARAM = 2     /* a parameter is out of range or not finite; *bad_param names it */
} cats_status;

/* Bits of the faults word: why a sample was rejected (the command was held). */
enum {
  CATS_FAULT_NOT_FINITE = 1u,   /* a measurement or reference value is NaN or infinite */
  CATS_FAULT_RANGE = 2u,        /* a measurement is outside params.range */
  CATS_FAULT_COMMAND = 4u       /* the law gave a non-finite command (memory left as it was) */
};

typedef enum cats_pid_discretisation {
  CATS_PID_EULER = 0,           /* I_k = I_{k-1} + Ts*e_{k-1} */
  CATS_PID_BACKWARD_EULER = 1,  /* I_k = I_{k-1} + Ts*e_k */
  CATS_PID_TUSTIN = 2           /* I_k = I_{k-1} + Ts*(e_{k-1} + e_k)/2 */
} cats_pid_discretisation;

typedef enum cats_derivative_source {
  CATS_DERIVATIVE_MEASURED = 0,            /* the velocity sensor */
  CATS_DERIVATIVE_FILTERED_DIFFERENCE = 1  /* s/(tau*s + 1) of the displacement, backward Euler */
} cats_derivative_source;

typedef enum cats_dobapc_discretisation {
  CATS_DOBAPC_EULER = 0,  /* forward Euler of eqs. (9), (11) */
  CATS_DOBAPC_ZOH = 1     /* the observer's exact decay over Ts: alpha_d = (1 - e^{-alpha Ts})/Ts */
} cats_dobapc_discretisation;

typedef enum cats_acceleration_source {
  CATS_ACCELERATION_OBSERVER = 0,  /* dx2/dt in dy3/dt from the observer, eq. (9) (stable) */
  CATS_ACCELERATION_NONE = 1       /* 0 (destabilises the loop; kept to show it) */
} cats_acceleration_source;

typedef enum cats_adrc_discretisation {
  CATS_ADRC_EULER = 0,  /* forward Euler ESO: needs omega_o*Ts < 2 */
  CATS_ADRC_ZOH = 1     /* exact ZOH model, poles e^{-omega_o Ts} */
} cats_adrc_discretisation;

#define CATS_EMB_REAL double
#define CATS_EMB_SUFFIX _d
#include "cats_embedded/cats_embedded_api.inc"
#undef CATS_EMB_REAL
#undef CATS_EMB_SUFFIX

#define CATS_EMB_REAL float
#define CATS_EMB_SUFFIX _f
#include "cats_embedded/cats_embedded_api.inc"
#undef CATS_EMB_REAL
#undef CATS_EMB_SUFFIX

#ifdef __cplusplus
}
#endif

#endif /* CATS_EMBEDDED_H */
