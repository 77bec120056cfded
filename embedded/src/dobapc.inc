/* dobapc, section 3 of the paper, sampled (include/cats/control/dobapc.hpp has the equations and
 * the zoh derivation). The order of every operation is the C++ original's: cats' sampled runs
 * are bit-identical to what they were before this library. One scalar type. */
#include "common.inc"

R N(cats_dobapc_default_torque_bound)(const N(cats_reduced_model) * m) {
  return (R)2.0 * m->piston_area_m2 * m->lever_arm_m * (m->supply_pressure_pa - m->passive_pressure_pa);
}

void N(cats_dobapc_default_params)(N(cats_dobapc_params) * p) {
  /* Table 2 and Table 1 */
  p->beta1 = (R)1.25e12;
  p->beta2 = (R)1.25e12;
  p->beta3 = (R)1e-3;
  p->beta4 = (R)1e-2;
  p->eta1 = (R)120.0;
  p->eta2 = (R)12.0;
  p->alpha = (R)2000.0;
  p->lambda = (R)250.0;
  p->t_hat0_nm = (R)0.0;
  p->b_hat0_n_m_s = (R)0.0;
  p->b_bounded = 0;
  p->b_min_n_m_s = (R)0.0;
  p->b_max_n_m_s = (R)0.0;
  p->t_hat_rate_limit_nm_per_s = (R)0.0;
  p->b_hat_rate_limit_n_m_s_per_s = (R)0.0;
  p->min_valve_pressure_drop_pa = (R)1e5;
  p->acceleration = CATS_ACCELERATION_OBSERVER;
  p->discretisation = CATS_DOBAPC_ZOH;
  p->model.inertia_kg_m2 = (R)2.45e6;
  p->model.piston_area_m2 = (R)0.283;
  p->model.initial_volume_m3 = (R)5.66e-2;
  p->model.lever_arm_m = (R)5.0;
  p->model.supply_pressure_pa = (R)2.5e7;
  p->model.tank_pressure_pa = (R)0.0;
  p->model.passive_pressure_pa = (R)5e5;
  p->model.valve_gain_m3_per_s_v_sqrt_pa = (R)1.43e-7;
  p->model.bulk_modulus_pa = (R)1e9;
  p->model.leakage_m3_per_s_pa = (R)1e-14;
  p->t_max_nm = N(cats_dobapc_default_torque_bound)(&p->model);
  p->t_min_nm = -p->t_max_nm;
  p->sample_period_s = (R)1e-3;
  p->command_limit_v = (R)10.0;
  N(ce_default_range)(&p->range);
}

#define CE_POS(v, hi) ((v) > 0 && (v) <= (hi))
#define CE_SYM(v, hi) ((v) >= -(hi) && (v) <= (hi))

cats_status N(cats_dobapc_init)(N(cats_dobapc) * c, const N(cats_dobapc_params) * p, const char** bad_param) {
  const N(cats_reduced_model)* m = &p->model;
  R alpha_ts;
  if (bad_param) *bad_param = 0;
  if (!c || !p) return CATS_ERR_NULL;
  /* [dobapc]'s ranges (src/control/dobapc.cpp); β1 = β2 = 0 is no adaptation */
  CE_CHECK(N(ce_within)(p->beta1, 0, (R)1e20), "beta1");
  CE_CHECK(N(ce_within)(p->beta2, 0, (R)1e20), "beta2");
  CE_CHECK(CE_POS(p->beta3, (R)1e20), "beta3");
  CE_CHECK(CE_POS(p->beta4, (R)1e20), "beta4");
  CE_CHECK(CE_POS(p->eta1, (R)1e7), "eta1");
  CE_CHECK(CE_POS(p->eta2, (R)1e7), "eta2");
  CE_CHECK(CE_POS(p->alpha, (R)1e7), "alpha");
  CE_CHECK(CE_POS(p->lambda, (R)1e7), "lambda");
  CE_CHECK(CE_SYM(p->t_hat0_nm, (R)1e12), "t_hat0_nm");
  CE_CHECK(CE_SYM(p->b_hat0_n_m_s, (R)1e15), "b_hat0_n_m_s");
  CE_CHECK(N(ce_finite)(p->t_min_nm), "t_min_nm");
  CE_CHECK(N(ce_finite)(p->t_max_nm) && p->t_min_nm < p->t_max_nm, "t_max_nm");
  CE_CHECK(p->t_hat0_nm >= p->t_min_nm && p->t_hat0_nm <= p->t_max_nm, "t_hat0_nm");
  CE_CHECK(p->b_bounded == 0 || p->b_bounded == 1, "b_bounded");
  /* one side may be ±inf (a bound on the other side only) */
  if (p->b_bounded) CE_CHECK(p->b_min_n_m_s < p->b_max_n_m_s, "b_max_n_m_s");
  CE_CHECK(p->t_hat_rate_limit_nm_per_s == 0 || CE_POS(p->t_hat_rate_limit_nm_per_s, (R)1e15), "t_hat_rate_limit_nm_per_s");
  CE_CHECK(p->b_hat_rate_limit_n_m_s_per_s == 0 || CE_POS(p->b_hat_rate_limit_n_m_s_per_s, (R)1e18),
           "b_hat_rate_limit_n_m_s_per_s");
  CE_CHECK(CE_POS(p->min_valve_pressure_drop_pa, (R)1e9), "min_valve_pressure_drop_pa");
  CE_CHECK(p->acceleration == CATS_ACCELERATION_OBSERVER || p->acceleration == CATS_ACCELERATION_NONE, "acceleration");
  CE_CHECK(p->discretisation == CATS_DOBAPC_EULER || p->discretisation == CATS_DOBAPC_ZOH, "discretisation");
  /* the model: positive where the law divides by it, Ps > Pt */
  CE_CHECK(CE_POS(m->inertia_kg_m2, (R)1e30), "model.inertia_kg_m2");
  CE_CHECK(CE_POS(m->piston_area_m2, (R)1e30), "model.piston_area_m2");
  CE_CHECK(CE_POS(m->initial_volume_m3, (R)1e30), "model.initial_volume_m3");
  CE_CHECK(CE_POS(m->lever_arm_m, (R)1e30), "model.lever_arm_m");
  CE_CHECK(CE_POS(m->valve_gain_m3_per_s_v_sqrt_pa, (R)1e30), "model.valve_gain_m3_per_s_v_sqrt_pa");
  CE_CHECK(CE_POS(m->bulk_modulus_pa, (R)1e30), "model.bulk_modulus_pa");
  CE_CHECK(N(ce_within)(m->leakage_m3_per_s_pa, 0, (R)1e30), "model.leakage_m3_per_s_pa");
  CE_CHECK(N(ce_within)(m->tank_pressure_pa, (R)-1e30, (R)1e30), "model.tank_pressure_pa");
  CE_CHECK(N(ce_within)(m->supply_pressure_pa, (R)-1e30, (R)1e30) && m->supply_pressure_pa > m->tank_pressure_pa,
           "model.supply_pressure_pa");
  CE_CHECK(N(ce_within)(m->passive_pressure_pa, m->tank_pressure_pa, m->supply_pressure_pa), "model.passive_pressure_pa");
  CE_CHECK(N(ce_finite)(p->sample_period_s) && p->sample_period_s > 0, "sample_period_s");
  CE_CHECK(p->command_limit_v > 0, "command_limit_v");
  CE_CHECK(N(ce_range_ok)(&p->range), "range");
  c->p = *p;
  c->t_min = p->t_min_nm;
  c->t_max = p->t_max_nm;
  c->b_min = p->b_bounded ? p->b_min_n_m_s : -CE_INF;
  c->b_max = p->b_bounded ? p->b_max_n_m_s : CE_INF;
  c->t_rate_max = p->t_hat_rate_limit_nm_per_s > 0 ? p->t_hat_rate_limit_nm_per_s : CE_INF;
  c->b_rate_max = p->b_hat_rate_limit_n_m_s_per_s > 0 ? p->b_hat_rate_limit_n_m_s_per_s : CE_INF;
  alpha_ts = p->alpha * p->sample_period_s;
  c->gain_ratio = (R)1.0;
  if (p->discretisation == CATS_DOBAPC_ZOH && alpha_ts > 0) c->gain_ratio = -CE_EXPM1(-alpha_ts) / alpha_ts;
  N(cats_dobapc_reset)(c);
  return CATS_OK;
}

#undef CE_POS
#undef CE_SYM

void N(cats_dobapc_reset)(N(cats_dobapc) * c) {
  c->m.v_hat_mps = (R)0.0;  /* the drive box starts at rest */
  c->m.t_hat_nm = N(ce_clamp)(c->p.t_hat0_nm, c->t_min, c->t_max);
  c->m.b_hat_n_m_s = N(ce_clamp)(c->p.b_hat0_n_m_s, c->b_min, c->b_max);
  c->u_last_v = (R)0.0;
  c->faults = 0u;
  c->fault_count = 0u;
}

void N(cats_dobapc_evaluate)(const N(cats_dobapc) * c, const N(cats_dobapc_memory) * mem, const N(cats_measurement) * y,
                          const N(cats_reference) * r, R rho, const R* x2_dot_given, N(cats_dobapc_terms) * k) {
  const N(cats_dobapc_params)* p = &c->p;
  const N(cats_reduced_model)* m = &p->model;
  const R J = m->inertia_kg_m2;
  const R A = m->piston_area_m2;
  const R L = m->lever_arm_m;
  const R a = (R)2.0 * A * L * L / J;
  const R x1 = y->x_m, x2 = y->v_mps, x3 = y->p1_pa, p2 = y->p2_pa;
  const R x2_hat = mem->v_hat_mps, t_hat = mem->t_hat_nm, b_hat = mem->b_hat_n_m_s;
  R gamma1, gamma2, t_rate, b_rate, x2_dot, h, drop;

  /* eq. (9): observer of x2, and its own estimate of the acceleration; rho = α_d/α */
  k->x2_tilde = x2 - x2_hat;
  k->x2_hat_dot = a * (x3 - p2) - L / J * t_hat - x2 / J * b_hat + rho * p->alpha * k->x2_tilde;

  /* eq. (15), general reference */
  k->e = x1 - r->x_m;
  k->e_dot = x2 - r->v_mps;
  k->s = k->e_dot + p->lambda * k->e;

  /* eq. (21) correctors, eq. (11) adaptation with the projection eq. (12) */
  gamma1 = -L * k->s * p->beta1 / (p->beta3 * J);
  gamma2 = -x2 * k->s * p->beta2 / (p->beta3 * J);
  t_rate = -p->beta1 * L / J * rho * k->x2_tilde + gamma1;
  if ((t_hat >= c->t_max && t_rate > 0) || (t_hat <= c->t_min && t_rate < 0)) t_rate = (R)0.0;
  b_rate = -p->beta2 * x2 / J * rho * k->x2_tilde + gamma2;
  if ((b_hat >= c->b_max && b_rate > 0) || (b_hat <= c->b_min && b_rate < 0)) b_rate = (R)0.0;
  k->t_hat_dot = N(ce_clamp)(t_rate, -c->t_rate_max, c->t_rate_max);
  k->b_hat_dot = N(ce_clamp)(b_rate, -c->b_rate_max, c->b_rate_max);

  /* eq. (17): virtual pressure command y3, inner-loop error z3 */
  k->y3 = p2 + (L / J * t_hat + x2 / J * b_hat + r->a_mps2 - p->lambda * k->e_dot - p->eta1 * k->s) / a;
  k->z3 = x3 - k->y3;

  /* ẏ3 with the observer's acceleration (dobapc.hpp says why) */
  x2_dot = k->x2_hat_dot;
  if (p->acceleration == CATS_ACCELERATION_NONE) x2_dot = (R)0.0;
  if (x2_dot_given) x2_dot = *x2_dot_given;
  k->s_dot = x2_dot - r->a_mps2 + p->lambda * k->e_dot;
  k->y3_dot = (L / J * k->t_hat_dot + x2_dot / J * b_hat + x2 / J * k->b_hat_dot + r->j_mps3 -
               p->lambda * (x2_dot - r->a_mps2) - p->eta1 * k->s_dot) /
              a;

  /* eq. (24) with Remark 2 */
  h = (m->initial_volume_m3 + A * x1) / m->bulk_modulus_pa;
  k->u_x = A * x2 + m->leakage_m3_per_s_pa * x3 + h * (k->y3_dot - p->eta2 * k->z3 - p->beta4 / p->beta3 * a * k->s);
  drop = k->u_x >= 0 ? m->supply_pressure_pa - x3 : x3 - m->tank_pressure_pa;
  k->r_sqrt_pa = CE_SQRT(drop < p->min_valve_pressure_drop_pa ? p->min_valve_pressure_drop_pa : drop)  /* std::max's order */;
  k->u_v = (R)2.0 * k->u_x / (m->valve_gain_m3_per_s_v_sqrt_pa * k->r_sqrt_pa);
}

R N(cats_dobapc_command)(const N(cats_dobapc) * c, const N(cats_dobapc_memory) * m, const N(cats_measurement) * y,
                         const N(cats_reference) * r) {
  N(cats_dobapc_terms) k;
  N(cats_dobapc_evaluate)(c, m, y, r, c->gain_ratio, 0, &k);
  return k.u_v;
}

/* Forward Euler on the (zoh: α_d-modified) rates, then eq. (12) after a discrete step: clamp into
 * the bounds. An update that is not a number keeps the previous, bounded value. */
static void N(dobapc_euler_step)(const N(cats_dobapc) * c, const N(cats_dobapc_memory) * m,
                                 const N(cats_dobapc_terms) * k, N(cats_dobapc_memory) * next) {
  const R ts = c->p.sample_period_s;
  N(cats_dobapc_memory) out;
  out.v_hat_mps = m->v_hat_mps + ts * k->x2_hat_dot;
  out.t_hat_nm = m->t_hat_nm + ts * k->t_hat_dot;
  out.b_hat_n_m_s = m->b_hat_n_m_s + ts * k->b_hat_dot;
  out.t_hat_nm = out.t_hat_nm != out.t_hat_nm ? m->t_hat_nm : N(ce_clamp)(out.t_hat_nm, c->t_min, c->t_max);
  out.b_hat_n_m_s = out.b_hat_n_m_s != out.b_hat_n_m_s ? m->b_hat_n_m_s : N(ce_clamp)(out.b_hat_n_m_s, c->b_min, c->b_max);
  *next = out;
}

void N(cats_dobapc_advance)(const N(cats_dobapc) * c, const N(cats_dobapc_memory) * m, const N(cats_measurement) * y,
                            const N(cats_reference) * r, N(cats_dobapc_memory) * next) {
  N(cats_dobapc_terms) k;
  N(cats_dobapc_evaluate)(c, m, y, r, c->gain_ratio, 0, &k);
  N(dobapc_euler_step)(c, m, &k, next);
}

R N(cats_dobapc_update)(const N(cats_dobapc) * c, const N(cats_dobapc_memory) * m, const N(cats_measurement) * y,
                        const N(cats_reference) * r, N(cats_dobapc_memory) * next) {
  N(cats_dobapc_terms) k;
  N(cats_dobapc_evaluate)(c, m, y, r, c->gain_ratio, 0, &k);
  N(dobapc_euler_step)(c, m, &k, next);
  return N(ce_limit)(k.u_v, c->p.command_limit_v);
}

R N(cats_dobapc_step)(N(cats_dobapc) * c, const N(cats_measurement) * y, const N(cats_reference) * r) {
  const N(cats_measurement_range)* g = &c->p.range;
  N(cats_dobapc_memory) next;
  R u;
  if (!N(ce_finite)(y->x_m) || !N(ce_finite)(y->v_mps) || !N(ce_finite)(y->p1_pa) || !N(ce_finite)(y->p2_pa) ||
      !N(ce_finite)(r->x_m) || !N(ce_finite)(r->v_mps) || !N(ce_finite)(r->a_mps2) || !N(ce_finite)(r->j_mps3)) {
    CE_REJECT(c, CATS_FAULT_NOT_FINITE);
  }
  if (!N(ce_within)(y->x_m, g->x_min_m, g->x_max_m) || !(N(ce_abs)(y->v_mps) <= g->v_max_mps) ||
      !N(ce_within)(y->p1_pa, g->p_min_pa, g->p_max_pa) || !N(ce_within)(y->p2_pa, g->p_min_pa, g->p_max_pa)) {
    CE_REJECT(c, CATS_FAULT_RANGE);
  }
  u = N(cats_dobapc_update)(c, &c->m, y, r, &next);
  if (!N(ce_finite)(u)) CE_REJECT(c, CATS_FAULT_COMMAND);
  c->m = next;
  c->u_last_v = u;
  return u;
}

void N(cats_dobapc_start)(N(cats_dobapc) * c, R u_v, const N(cats_measurement) * y, const N(cats_reference) * r) {
  /* Bumpless: the observer set on the measured velocity (x̃2 = 0) and T̂ chosen so that the law
   * gives u_v at (y, r). u is affine in T̂ on either metering edge (through y3 and the observer's
   * acceleration), so two secant steps on that edge land on it to rounding; T̂ stays within its
   * bounds (a command it cannot reach leaves T̂ at the bound). */
  const R u = N(ce_limit)(u_v, c->p.command_limit_v);
  int i;
  N(cats_dobapc_reset)(c);
  c->u_last_v = u;
  if (!N(ce_finite)(y->v_mps) || !N(ce_finite)(y->x_m) || !N(ce_finite)(y->p1_pa) || !N(ce_finite)(y->p2_pa)) return;
  c->m.v_hat_mps = y->v_mps;
  for (i = 0; i < 3; ++i) {
    N(cats_dobapc_terms) k0, k1;
    N(cats_dobapc_memory) probe = c->m;
    const R step = (R)1e3 + N(ce_abs)(c->m.t_hat_nm) * (R)1e-3;
    R target, slope, t_new;
    N(cats_dobapc_evaluate)(c, &c->m, y, r, c->gain_ratio, 0, &k0);
    probe.t_hat_nm = c->m.t_hat_nm + step;
    N(cats_dobapc_evaluate)(c, &probe, y, r, c->gain_ratio, 0, &k1);
    /* the u_x that gives u on the edge of u's sign: u = 2·u_x/(kq·kv·R) */
    {
      const N(cats_reduced_model)* m = &c->p.model;
      const R drop = u >= 0 ? m->supply_pressure_pa - y->p1_pa : y->p1_pa - m->tank_pressure_pa;
      const R rs = CE_SQRT(drop > c->p.min_valve_pressure_drop_pa ? drop : c->p.min_valve_pressure_drop_pa);
      target = u * m->valve_gain_m3_per_s_v_sqrt_pa * rs / (R)2.0;
    }
    slope = (k1.u_x - k0.u_x) / step;
    if (!(slope != 0) || !N(ce_finite)(slope)) return;
    t_new = N(ce_clamp)(c->m.t_hat_nm + (target - k0.u_x) / slope, c->t_min, c->t_max);
    if (!N(ce_finite)(t_new)) return;
    c->m.t_hat_nm = t_new;
  }
}

#include "common_end.inc"
