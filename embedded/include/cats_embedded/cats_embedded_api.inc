/* cats_embedded's types and functions for one scalar type: cats_embedded.h includes this file
 * twice, with CATS_EMB_REAL = double and suffix _d, then float and _f. No include guard on
 * purpose. Units are SI and carried in the names (V, m, s, Pa, N·m). */
#ifndef CATS_EMB_CAT
#define CATS_EMB_CAT2(a, b) a##b
#define CATS_EMB_CAT(a, b) CATS_EMB_CAT2(a, b)
#define CATS_EMB_NAME(n) CATS_EMB_CAT(n, CATS_EMB_SUFFIX)
#endif

/* One sample of the sensors: displacement x1, velocity x2, active and passive pressures. */
typedef struct CATS_EMB_NAME(cats_measurement) {
  CATS_EMB_REAL x_m, v_mps, p1_pa, p2_pa;
} CATS_EMB_NAME(cats_measurement);

/* The reference x_d and the derivatives a tracking law reads (0 for a set point). */
typedef struct CATS_EMB_NAME(cats_reference) {
  CATS_EMB_REAL x_m, v_mps, a_mps2, j_mps3;
} CATS_EMB_NAME(cats_reference);

/* The plausible range of each measurement a law reads; outside it the step holds the command. */
typedef struct CATS_EMB_NAME(cats_measurement_range) {
  CATS_EMB_REAL x_min_m, x_max_m;      /* displacement */
  CATS_EMB_REAL v_max_mps;             /* |velocity| */
  CATS_EMB_REAL p_min_pa, p_max_pa;    /* both pressures */
} CATS_EMB_NAME(cats_measurement_range);

/* ---- PID, eq. (29): u = kp·e + ki·∫e + kd·ė, e = x_d − x1 (include/cats/control/pid.hpp) ---- */
typedef struct CATS_EMB_NAME(cats_pid_params) {
  CATS_EMB_REAL kp_v_per_m, ki_v_per_m_s, kd_v_s_per_m;
  int anti_windup;  /* 1: conditional integration while the command is limited */
  cats_pid_discretisation discretisation;
  cats_derivative_source derivative_source;
  CATS_EMB_REAL derivative_filter_time_constant_s;  /* tau >= 0 (0: a pure difference) */
  CATS_EMB_REAL initial_position_m;                 /* w(0) of the differentiator */
  CATS_EMB_REAL sample_period_s;                    /* Ts > 0 */
  CATS_EMB_REAL command_limit_v;                    /* u within ±this, > 0 */
  CATS_EMB_NAME(cats_measurement_range) range;
} CATS_EMB_NAME(cats_pid_params);

/* The law's memory: S = I + c·Ts·e (c = 0, 1, 1/2 for euler, backward_euler, tustin) and w. */
typedef struct CATS_EMB_NAME(cats_pid_memory) {
  CATS_EMB_REAL integral_m_s;
  CATS_EMB_REAL position_filter_m;
} CATS_EMB_NAME(cats_pid_memory);

typedef struct CATS_EMB_NAME(cats_pid) {
  CATS_EMB_NAME(cats_pid_params) p;  /* validated copy */
  CATS_EMB_REAL c_ts_s;              /* c·Ts */
  CATS_EMB_REAL tau_plus_ts_s;       /* tau + Ts */
  CATS_EMB_NAME(cats_pid_memory) m;
  CATS_EMB_REAL u_last_v;
  unsigned faults;                   /* CATS_FAULT_* bits, sticky until reset */
  unsigned long fault_count;         /* rejected samples */
} CATS_EMB_NAME(cats_pid);

void CATS_EMB_NAME(cats_pid_default_params)(CATS_EMB_NAME(cats_pid_params) * p);
cats_status CATS_EMB_NAME(cats_pid_init)(CATS_EMB_NAME(cats_pid) * c, const CATS_EMB_NAME(cats_pid_params) * p,
                                         const char** bad_param);
void CATS_EMB_NAME(cats_pid_reset)(CATS_EMB_NAME(cats_pid) * c);
void CATS_EMB_NAME(cats_pid_start)(CATS_EMB_NAME(cats_pid) * c, CATS_EMB_REAL u_v,
                                   const CATS_EMB_NAME(cats_measurement) * y, const CATS_EMB_NAME(cats_reference) * r);
CATS_EMB_REAL CATS_EMB_NAME(cats_pid_step)(CATS_EMB_NAME(cats_pid) * c, const CATS_EMB_NAME(cats_measurement) * y,
                                           const CATS_EMB_NAME(cats_reference) * r);
/* The law on a caller's memory: the command before the limit; the memory after one sample with
 * the applied (limited) command; both at once (returns the limited command). No checks. */
CATS_EMB_REAL CATS_EMB_NAME(cats_pid_command)(const CATS_EMB_NAME(cats_pid) * c, const CATS_EMB_NAME(cats_pid_memory) * m,
                                              const CATS_EMB_NAME(cats_measurement) * y,
                                              const CATS_EMB_NAME(cats_reference) * r);
void CATS_EMB_NAME(cats_pid_advance)(const CATS_EMB_NAME(cats_pid) * c, const CATS_EMB_NAME(cats_pid_memory) * m,
                                     const CATS_EMB_NAME(cats_measurement) * y, const CATS_EMB_NAME(cats_reference) * r,
                                     CATS_EMB_REAL u_applied_v, CATS_EMB_NAME(cats_pid_memory) * next);
CATS_EMB_REAL CATS_EMB_NAME(cats_pid_update)(const CATS_EMB_NAME(cats_pid) * c, const CATS_EMB_NAME(cats_pid_memory) * m,
                                             const CATS_EMB_NAME(cats_measurement) * y,
                                             const CATS_EMB_NAME(cats_reference) * r,
                                             CATS_EMB_NAME(cats_pid_memory) * next);

/* ---- dobapc, section 3 of the paper (include/cats/control/dobapc.hpp) ---- */
/* The controller's nominal model, Table 1. */
typedef struct CATS_EMB_NAME(cats_reduced_model) {
  CATS_EMB_REAL inertia_kg_m2, piston_area_m2, initial_volume_m3, lever_arm_m;
  CATS_EMB_REAL supply_pressure_pa, tank_pressure_pa, passive_pressure_pa;
  CATS_EMB_REAL valve_gain_m3_per_s_v_sqrt_pa, bulk_modulus_pa, leakage_m3_per_s_pa;
} CATS_EMB_NAME(cats_reduced_model);

typedef struct CATS_EMB_NAME(cats_dobapc_params) {
  CATS_EMB_REAL beta1, beta2, beta3, beta4, eta1, eta2;
  CATS_EMB_REAL alpha, lambda;                   /* 1/s */
  CATS_EMB_REAL t_hat0_nm, b_hat0_n_m_s;         /* initial estimates */
  CATS_EMB_REAL t_min_nm, t_max_nm;              /* eq. (12) projection of T̂ */
  int b_bounded;                                 /* 1: B̂ within [b_min, b_max] */
  CATS_EMB_REAL b_min_n_m_s, b_max_n_m_s;
  CATS_EMB_REAL t_hat_rate_limit_nm_per_s;       /* |dT̂/dt| limit; 0: none */
  CATS_EMB_REAL b_hat_rate_limit_n_m_s_per_s;    /* |dB̂/dt| limit; 0: none */
  CATS_EMB_REAL min_valve_pressure_drop_pa;      /* R >= √(this) */
  cats_acceleration_source acceleration;
  cats_dobapc_discretisation discretisation;
  CATS_EMB_NAME(cats_reduced_model) model;
  CATS_EMB_REAL sample_period_s, command_limit_v;
  CATS_EMB_NAME(cats_measurement_range) range;
} CATS_EMB_NAME(cats_dobapc_params);

typedef struct CATS_EMB_NAME(cats_dobapc_memory) {
  CATS_EMB_REAL v_hat_mps, t_hat_nm, b_hat_n_m_s;  /* x̂2, T̂, B̂ */
} CATS_EMB_NAME(cats_dobapc_memory);

/* Every intermediate of one evaluation of the law (for logging and tests). */
typedef struct CATS_EMB_NAME(cats_dobapc_terms) {
  CATS_EMB_REAL x2_tilde, x2_hat_dot, t_hat_dot, b_hat_dot;
  CATS_EMB_REAL e, e_dot, s, s_dot, y3, y3_dot, z3;
  CATS_EMB_REAL u_x, r_sqrt_pa, u_v;
} CATS_EMB_NAME(cats_dobapc_terms);

typedef struct CATS_EMB_NAME(cats_dobapc) {
  CATS_EMB_NAME(cats_dobapc_params) p;
  CATS_EMB_REAL t_min, t_max, b_min, b_max;  /* ±inf where unbounded */
  CATS_EMB_REAL t_rate_max, b_rate_max;      /* +inf where unlimited */
  CATS_EMB_REAL gain_ratio;                  /* alpha_d/alpha: (1 − e^{−αTs})/(αTs) for zoh, 1 for euler */
  CATS_EMB_NAME(cats_dobapc_memory) m;
  CATS_EMB_REAL u_last_v;
  unsigned faults;
  unsigned long fault_count;
} CATS_EMB_NAME(cats_dobapc);

void CATS_EMB_NAME(cats_dobapc_default_params)(CATS_EMB_NAME(cats_dobapc_params) * p);
/* ±2·A·L·(Ps − P2): the default T̂ bound (default_params sets it). */
CATS_EMB_REAL CATS_EMB_NAME(cats_dobapc_default_torque_bound)(const CATS_EMB_NAME(cats_reduced_model) * m);
cats_status CATS_EMB_NAME(cats_dobapc_init)(CATS_EMB_NAME(cats_dobapc) * c, const CATS_EMB_NAME(cats_dobapc_params) * p,
                                            const char** bad_param);
void CATS_EMB_NAME(cats_dobapc_reset)(CATS_EMB_NAME(cats_dobapc) * c);
void CATS_EMB_NAME(cats_dobapc_start)(CATS_EMB_NAME(cats_dobapc) * c, CATS_EMB_REAL u_v,
                                      const CATS_EMB_NAME(cats_measurement) * y, const CATS_EMB_NAME(cats_reference) * r);
CATS_EMB_REAL CATS_EMB_NAME(cats_dobapc_step)(CATS_EMB_NAME(cats_dobapc) * c, const CATS_EMB_NAME(cats_measurement) * y,
                                              const CATS_EMB_NAME(cats_reference) * r);
/* The law's terms with the observer gain ratio rho (gain_ratio in sampled mode, 1 continuous);
 * x2_dot_given: null, or the acceleration to use in ẏ3 (an oracle for tests). */
void CATS_EMB_NAME(cats_dobapc_evaluate)(const CATS_EMB_NAME(cats_dobapc) * c, const CATS_EMB_NAME(cats_dobapc_memory) * m,
                                      const CATS_EMB_NAME(cats_measurement) * y, const CATS_EMB_NAME(cats_reference) * r,
                                      CATS_EMB_REAL rho, const CATS_EMB_REAL* x2_dot_given,
                                      CATS_EMB_NAME(cats_dobapc_terms) * k);
CATS_EMB_REAL CATS_EMB_NAME(cats_dobapc_command)(const CATS_EMB_NAME(cats_dobapc) * c,
                                                 const CATS_EMB_NAME(cats_dobapc_memory) * m,
                                                 const CATS_EMB_NAME(cats_measurement) * y,
                                                 const CATS_EMB_NAME(cats_reference) * r);
void CATS_EMB_NAME(cats_dobapc_advance)(const CATS_EMB_NAME(cats_dobapc) * c, const CATS_EMB_NAME(cats_dobapc_memory) * m,
                                        const CATS_EMB_NAME(cats_measurement) * y, const CATS_EMB_NAME(cats_reference) * r,
                                        CATS_EMB_NAME(cats_dobapc_memory) * next);
CATS_EMB_REAL CATS_EMB_NAME(cats_dobapc_update)(const CATS_EMB_NAME(cats_dobapc) * c,
                                                const CATS_EMB_NAME(cats_dobapc_memory) * m,
                                                const CATS_EMB_NAME(cats_measurement) * y,
                                                const CATS_EMB_NAME(cats_reference) * r,
                                                CATS_EMB_NAME(cats_dobapc_memory) * next);

/* ---- ADRC: ESO + PD on the estimates (include/cats/control/adrc.hpp) ---- */
typedef struct CATS_EMB_NAME(cats_adrc_params) {
  CATS_EMB_REAL omega_c_rad_per_s, omega_o_rad_per_s, b0_mps3_per_v;
  CATS_EMB_REAL model_spring_rad_per_s;  /* ω_m >= 0 (0: Gao's LADRC) */
  CATS_EMB_REAL initial_position_m;      /* z1(0) */
  cats_adrc_discretisation discretisation;
  CATS_EMB_REAL sample_period_s, command_limit_v;
  CATS_EMB_NAME(cats_measurement_range) range;
} CATS_EMB_NAME(cats_adrc_params);

/* z = [x̂1 (m), x̂2 (m/s), x̂3 (m/s²), f̂ (m/s³)] */
typedef struct CATS_EMB_NAME(cats_adrc_memory) {
  CATS_EMB_REAL z[4];
} CATS_EMB_NAME(cats_adrc_memory);

typedef struct CATS_EMB_NAME(cats_adrc) {
  CATS_EMB_NAME(cats_adrc_params) p;
  CATS_EMB_REAL k[3];        /* [ω_c³, 3ω_c², 3ω_c] */
  CATS_EMB_REAL l[4];        /* the continuous ESO gain (euler) */
  CATS_EMB_REAL spring2;     /* ω_m² */
  CATS_EMB_REAL phi[4][4];   /* zoh: Φ̃ = DΦD⁻¹, D = diag(1, Ts, Ts², Ts³), [row][col] */
  CATS_EMB_REAL gain[4];     /* zoh: L̃ = D·L_d */
  CATS_EMB_REAL d[4];        /* diag of D */
  CATS_EMB_NAME(cats_adrc_memory) m;
  CATS_EMB_REAL u_last_v;
  unsigned faults;
  unsigned long fault_count;
} CATS_EMB_NAME(cats_adrc);

void CATS_EMB_NAME(cats_adrc_default_params)(CATS_EMB_NAME(cats_adrc_params) * p);
cats_status CATS_EMB_NAME(cats_adrc_init)(CATS_EMB_NAME(cats_adrc) * c, const CATS_EMB_NAME(cats_adrc_params) * p,
                                          const char** bad_param);
void CATS_EMB_NAME(cats_adrc_reset)(CATS_EMB_NAME(cats_adrc) * c);
void CATS_EMB_NAME(cats_adrc_start)(CATS_EMB_NAME(cats_adrc) * c, CATS_EMB_REAL u_v,
                                    const CATS_EMB_NAME(cats_measurement) * y, const CATS_EMB_NAME(cats_reference) * r);
CATS_EMB_REAL CATS_EMB_NAME(cats_adrc_step)(CATS_EMB_NAME(cats_adrc) * c, const CATS_EMB_NAME(cats_measurement) * y,
                                            const CATS_EMB_NAME(cats_reference) * r);
CATS_EMB_REAL CATS_EMB_NAME(cats_adrc_command)(const CATS_EMB_NAME(cats_adrc) * c, const CATS_EMB_NAME(cats_adrc_memory) * m,
                                               const CATS_EMB_NAME(cats_reference) * r);
void CATS_EMB_NAME(cats_adrc_advance)(const CATS_EMB_NAME(cats_adrc) * c, const CATS_EMB_NAME(cats_adrc_memory) * m,
                                      const CATS_EMB_NAME(cats_measurement) * y, CATS_EMB_REAL u_applied_v,
                                      CATS_EMB_NAME(cats_adrc_memory) * next);
CATS_EMB_REAL CATS_EMB_NAME(cats_adrc_update)(const CATS_EMB_NAME(cats_adrc) * c, const CATS_EMB_NAME(cats_adrc_memory) * m,
                                              const CATS_EMB_NAME(cats_measurement) * y,
                                              const CATS_EMB_NAME(cats_reference) * r,
                                              CATS_EMB_NAME(cats_adrc_memory) * next);
