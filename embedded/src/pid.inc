/* PID, eq. (29), sampled (include/cats/control/pid.hpp has the derivation). One scalar type. */
#include "common.inc"

void N(cats_pid_default_params)(N(cats_pid_params) * p) {
  p->kp_v_per_m = (R)2000.0;
  p->ki_v_per_m_s = (R)500.0;
  p->kd_v_s_per_m = (R)100.0;
  p->anti_windup = 0;
  p->discretisation = CATS_PID_EULER;
  p->derivative_source = CATS_DERIVATIVE_MEASURED;
  p->derivative_filter_time_constant_s = (R)1e-3;
  p->initial_position_m = (R)0.0;
  p->sample_period_s = (R)1e-3;
  p->command_limit_v = (R)10.0;
  N(ce_default_range)(&p->range);
}

cats_status N(cats_pid_init)(N(cats_pid) * c, const N(cats_pid_params) * p, const char** bad_param) {
  R weight = (R)0.0;
  if (bad_param) *bad_param = 0;
  if (!c || !p) return CATS_ERR_NULL;
  /* [pid]'s ranges (src/control/pid.cpp) */
  CE_CHECK(N(ce_within)(p->kp_v_per_m, 0, (R)1e10), "kp_v_per_m");
  CE_CHECK(N(ce_within)(p->ki_v_per_m_s, 0, (R)1e10), "ki_v_per_m_s");
  CE_CHECK(N(ce_within)(p->kd_v_s_per_m, 0, (R)1e7), "kd_v_s_per_m");
  CE_CHECK(p->anti_windup == 0 || p->anti_windup == 1, "anti_windup");
  CE_CHECK(p->discretisation == CATS_PID_EULER || p->discretisation == CATS_PID_BACKWARD_EULER ||
               p->discretisation == CATS_PID_TUSTIN,
           "discretisation");
  CE_CHECK(p->derivative_source == CATS_DERIVATIVE_MEASURED ||
               p->derivative_source == CATS_DERIVATIVE_FILTERED_DIFFERENCE,
           "derivative_source");
  CE_CHECK(N(ce_within)(p->derivative_filter_time_constant_s, 0, (R)100.0), "derivative_filter_time_constant_s");
  CE_CHECK(N(ce_finite)(p->initial_position_m), "initial_position_m");
  CE_CHECK(N(ce_finite)(p->sample_period_s) && p->sample_period_s > 0, "sample_period_s");
  CE_CHECK(p->command_limit_v > 0, "command_limit_v");
  CE_CHECK(N(ce_range_ok)(&p->range), "range");
  c->p = *p;
  /* c in S_k = I_k + c·Ts·e_k */
  if (p->discretisation == CATS_PID_BACKWARD_EULER) weight = (R)1.0;
  if (p->discretisation == CATS_PID_TUSTIN) weight = (R)0.5;
  c->c_ts_s = weight * p->sample_period_s;
  c->tau_plus_ts_s = p->derivative_filter_time_constant_s + p->sample_period_s;
  N(cats_pid_reset)(c);
  return CATS_OK;
}

void N(cats_pid_reset)(N(cats_pid) * c) {
  c->m.integral_m_s = (R)0.0;
  c->m.position_filter_m = c->p.initial_position_m;
  c->u_last_v = (R)0.0;
  c->faults = 0u;
  c->fault_count = 0u;
}

static R N(pid_velocity)(const N(cats_pid) * c, const N(cats_pid_memory) * m, const N(cats_measurement) * y) {
  if (c->p.derivative_source != CATS_DERIVATIVE_FILTERED_DIFFERENCE) return y->v_mps;
  return (y->x_m - m->position_filter_m) / c->tau_plus_ts_s;  /* v_k = (x_k − w_{k−1})/(τ + Ts) */
}

R N(cats_pid_command)(const N(cats_pid) * c, const N(cats_pid_memory) * m, const N(cats_measurement) * y,
                      const N(cats_reference) * r) {
  const R e = r->x_m - y->x_m;
  const R de = r->v_mps - N(pid_velocity)(c, m, y);
  const R integral = m->integral_m_s + c->c_ts_s * e;
  return c->p.kp_v_per_m * e + c->p.ki_v_per_m_s * integral + c->p.kd_v_s_per_m * de; /* eq. (29) */
}

void N(cats_pid_advance)(const N(cats_pid) * c, const N(cats_pid_memory) * m, const N(cats_measurement) * y,
                         const N(cats_reference) * r, R u_applied_v, N(cats_pid_memory) * next) {
  const R e = r->x_m - y->x_m;
  R rate = e;
  N(cats_pid_memory) out = *m;
  if (c->p.anti_windup) {
    /* conditional integration: stop while the command is limited and e drives it further */
    const R u = N(cats_pid_command)(c, m, y, r);
    if (u != u_applied_v && e * u > 0) rate = (R)0.0;
  }
  out.integral_m_s = m->integral_m_s + c->p.sample_period_s * rate;  /* S += Ts·e for every rule */
  if (c->p.derivative_source == CATS_DERIVATIVE_FILTERED_DIFFERENCE) {
    const R v = N(pid_velocity)(c, m, y);
    out.position_filter_m = y->x_m - c->p.derivative_filter_time_constant_s * v;  /* w_k = x_k − τ·v_k */
  }
  *next = out;
}

R N(cats_pid_update)(const N(cats_pid) * c, const N(cats_pid_memory) * m, const N(cats_measurement) * y,
                     const N(cats_reference) * r, N(cats_pid_memory) * next) {
  const R u = N(ce_limit)(N(cats_pid_command)(c, m, y, r), c->p.command_limit_v);
  N(cats_pid_advance)(c, m, y, r, u, next);
  return u;
}

R N(cats_pid_step)(N(cats_pid) * c, const N(cats_measurement) * y, const N(cats_reference) * r) {
  const int measured = c->p.derivative_source == CATS_DERIVATIVE_MEASURED;
  N(cats_pid_memory) next;
  R u;
  if (!N(ce_finite)(y->x_m) || (measured && !N(ce_finite)(y->v_mps)) || !N(ce_finite)(r->x_m) ||
      !N(ce_finite)(r->v_mps)) {
    CE_REJECT(c, CATS_FAULT_NOT_FINITE);
  }
  if (!N(ce_within)(y->x_m, c->p.range.x_min_m, c->p.range.x_max_m) ||
      (measured && !(N(ce_abs)(y->v_mps) <= c->p.range.v_max_mps))) {
    CE_REJECT(c, CATS_FAULT_RANGE);
  }
  u = N(cats_pid_update)(c, &c->m, y, r, &next);
  if (!N(ce_finite)(u)) CE_REJECT(c, CATS_FAULT_COMMAND);
  c->m = next;
  c->u_last_v = u;
  return u;
}

void N(cats_pid_start)(N(cats_pid) * c, R u_v, const N(cats_measurement) * y, const N(cats_reference) * r) {
  /* Bumpless: the differentiator settled at x (its velocity 0) and the integral back-calculated
   * so that cats_pid_command at (y, r) is u_v. Without an integral (ki = 0) nothing can absorb
   * the difference: the first step gives the PD command. */
  const R u = N(ce_limit)(u_v, c->p.command_limit_v);
  N(cats_pid_reset)(c);
  c->u_last_v = u;
  if (!N(ce_finite)(y->x_m) || !N(ce_finite)(r->x_m) || !N(ce_finite)(r->v_mps)) return;
  if (c->p.derivative_source == CATS_DERIVATIVE_FILTERED_DIFFERENCE) c->m.position_filter_m = y->x_m;
  if (c->p.ki_v_per_m_s > 0) {
    const R e = r->x_m - y->x_m;
    const R de = r->v_mps - N(pid_velocity)(c, &c->m, y);
    if (!N(ce_finite)(de)) return;
    c->m.integral_m_s = (u - c->p.kp_v_per_m * e - c->p.kd_v_s_per_m * de) / c->p.ki_v_per_m_s - c->c_ts_s * e;
  }
}

#include "common_end.inc"
