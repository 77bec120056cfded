/* ADRC: extended state observer + PD on the estimates, sampled (include/cats/control/adrc.hpp has
 * the equations, the zoh discretisation and the Ackermann gain). The sums and the 4×4 inverse
 * below follow the operation order of the Eigen code cats used before this library (Eigen 3.4 on
 * SSE2: M·v sums left to right, v·M as (p0 + p2) + (p1 + p3), the inverse is Eigen's 2×2-block
 * algorithm), so that cats' sampled runs stayed bit-identical. One scalar type. */
#include "common.inc"

void N(cats_adrc_default_params)(N(cats_adrc_params) * p) {
  /* ours, docs/adrc.md */
  p->omega_c_rad_per_s = (R)50.0;
  p->omega_o_rad_per_s = (R)400.0;
  p->b0_mps3_per_v = (R)35.2;
  p->model_spring_rad_per_s = (R)0.0;
  p->initial_position_m = (R)0.0;
  p->discretisation = CATS_ADRC_ZOH;
  p->sample_period_s = (R)1e-3;
  p->command_limit_v = (R)10.0;
  N(ce_default_range)(&p->range);
}

/* The pair arithmetic of Eigen's SSE2 4×4 inverse, lane by lane. */
typedef struct N(ce_pk) { R v[2]; } N(ce_pk);
static inline N(ce_pk) N(pk)(R a, R b) { N(ce_pk) r; r.v[0] = a; r.v[1] = b; return r; }
static inline N(ce_pk) N(pmul)(N(ce_pk) a, N(ce_pk) b) { return N(pk)(a.v[0] * b.v[0], a.v[1] * b.v[1]); }
static inline N(ce_pk) N(padd)(N(ce_pk) a, N(ce_pk) b) { return N(pk)(a.v[0] + b.v[0], a.v[1] + b.v[1]); }
static inline N(ce_pk) N(psub)(N(ce_pk) a, N(ce_pk) b) { return N(pk)(a.v[0] - b.v[0], a.v[1] - b.v[1]); }
/* _mm_shuffle_pd(a, b, mask) */
static inline N(ce_pk) N(swz)(N(ce_pk) a, N(ce_pk) b, int mask) { return N(pk)(a.v[mask & 1], b.v[(mask >> 1) & 1]); }
static inline N(ce_pk) N(dup)(N(ce_pk) a, int lane) { return N(pk)(a.v[lane], a.v[lane]); }

/* inv = m⁻¹, both column-major (x[i + 4j] = X(i, j)). */
static void N(inverse4)(const R* d, R* res) {
  const N(ce_pk) A1 = N(pk)(d[0], d[1]), B1 = N(pk)(d[2], d[3]), A2 = N(pk)(d[4], d[5]), B2 = N(pk)(d[6], d[7]);
  const N(ce_pk) C1 = N(pk)(d[8], d[9]), D1 = N(pk)(d[10], d[11]), C2 = N(pk)(d[12], d[13]), D2 = N(pk)(d[14], d[15]);
  N(ce_pk) dA, dB, dC, dD, AB1, AB2, DC1, DC2, d1, d2, det, rd, rn, iA1, iA2, iB1, iB2, iC1, iC2, iD1, iD2, o;
  dA = N(pmul)(A1, N(swz)(A2, A2, 1));
  dA = N(psub)(dA, N(dup)(dA, 1));
  dB = N(pmul)(B1, N(swz)(B2, B2, 1));
  dB = N(psub)(dB, N(dup)(dB, 1));
  dC = N(pmul)(C1, N(swz)(C2, C2, 1));
  dC = N(psub)(dC, N(dup)(dC, 1));
  dD = N(pmul)(D1, N(swz)(D2, D2, 1));
  dD = N(psub)(dD, N(dup)(dD, 1));
  AB1 = N(pmul)(B1, N(dup)(A2, 1));
  AB2 = N(pmul)(B2, N(dup)(A1, 0));
  AB1 = N(psub)(AB1, N(pmul)(B2, N(dup)(A1, 1)));
  AB2 = N(psub)(AB2, N(pmul)(B1, N(dup)(A2, 0)));
  DC1 = N(pmul)(C1, N(dup)(D2, 1));
  DC2 = N(pmul)(C2, N(dup)(D1, 0));
  DC1 = N(psub)(DC1, N(pmul)(C2, N(dup)(D1, 1)));
  DC2 = N(psub)(DC2, N(pmul)(C1, N(dup)(D2, 0)));
  d1 = N(pmul)(AB1, N(swz)(DC1, DC2, 0));
  d2 = N(pmul)(AB2, N(swz)(DC1, DC2, 3));
  rd = N(padd)(d1, d2);
  rd = N(padd)(rd, N(dup)(rd, 1));
  d1 = N(pmul)(dA, dD);
  d2 = N(pmul)(dB, dC);
  det = N(padd)(d1, d2);
  det = N(psub)(det, rd);
  det = N(dup)(det, 0);
  rd = N(pk)((R)1.0 / det.v[0], (R)1.0 / det.v[1]);
  iD1 = N(pmul)(AB1, N(dup)(C1, 0));
  iD2 = N(pmul)(AB1, N(dup)(C2, 0));
  iD1 = N(padd)(iD1, N(pmul)(AB2, N(dup)(C1, 1)));
  iD2 = N(padd)(iD2, N(pmul)(AB2, N(dup)(C2, 1)));
  dA = N(dup)(dA, 0);
  iD1 = N(psub)(N(pmul)(D1, dA), iD1);
  iD2 = N(psub)(N(pmul)(D2, dA), iD2);
  iA1 = N(pmul)(DC1, N(dup)(B1, 0));
  iA2 = N(pmul)(DC1, N(dup)(B2, 0));
  iA1 = N(padd)(iA1, N(pmul)(DC2, N(dup)(B1, 1)));
  iA2 = N(padd)(iA2, N(pmul)(DC2, N(dup)(B2, 1)));
  dD = N(dup)(dD, 0);
  iA1 = N(psub)(N(pmul)(A1, dD), iA1);
  iA2 = N(psub)(N(pmul)(A2, dD), iA2);
  iB1 = N(pmul)(D1, N(swz)(AB2, AB1, 1));
  iB2 = N(pmul)(D2, N(swz)(AB2, AB1, 1));
  iB1 = N(psub)(iB1, N(pmul)(N(swz)(D1, D1, 1), N(swz)(AB2, AB1, 2)));
  iB2 = N(psub)(iB2, N(pmul)(N(swz)(D2, D2, 1), N(swz)(AB2, AB1, 2)));
  dB = N(dup)(dB, 0);
  iB1 = N(psub)(N(pmul)(C1, dB), iB1);
  iB2 = N(psub)(N(pmul)(C2, dB), iB2);
  iC1 = N(pmul)(A1, N(swz)(DC2, DC1, 1));
  iC2 = N(pmul)(A2, N(swz)(DC2, DC1, 1));
  iC1 = N(psub)(iC1, N(pmul)(N(swz)(A1, A1, 1), N(swz)(DC2, DC1, 2)));
  iC2 = N(psub)(iC2, N(pmul)(N(swz)(A2, A2, 1), N(swz)(DC2, DC1, 2)));
  dC = N(dup)(dC, 0);
  iC1 = N(psub)(N(pmul)(B1, dC), iC1);
  iC2 = N(psub)(N(pmul)(B2, dC), iC2);
  d1 = N(pk)(rd.v[0], -rd.v[1]);  /* the sign masks */
  d2 = N(pk)(-rd.v[0], rd.v[1]);
  rn = d1;
  o = N(pmul)(N(swz)(iA2, iA1, 3), rn); res[0] = o.v[0]; res[1] = o.v[1];
  o = N(pmul)(N(swz)(iA2, iA1, 0), d2); res[4] = o.v[0]; res[5] = o.v[1];
  o = N(pmul)(N(swz)(iB2, iB1, 3), rn); res[2] = o.v[0]; res[3] = o.v[1];
  o = N(pmul)(N(swz)(iB2, iB1, 0), d2); res[6] = o.v[0]; res[7] = o.v[1];
  o = N(pmul)(N(swz)(iC2, iC1, 3), rn); res[8] = o.v[0]; res[9] = o.v[1];
  o = N(pmul)(N(swz)(iC2, iC1, 0), d2); res[12] = o.v[0]; res[13] = o.v[1];
  o = N(pmul)(N(swz)(iD2, iD1, 3), rn); res[10] = o.v[0]; res[11] = o.v[1];
  o = N(pmul)(N(swz)(iD2, iD1, 0), d2); res[14] = o.v[0]; res[15] = o.v[1];
}

/* Φ̃ = D·Φ·D⁻¹ over Ts: x = ω_m·Ts, f1 = sin x/x, f2 = (1 − cos x)/x², f3 = (x − sin x)/x³
 * (series below 0.1, where f3's direct form loses digits). */
static void N(scaled_transition)(R spring_rad_per_s, R ts, R phi[4][4]) {
  const R x = spring_rad_per_s * ts;
  const R x2 = x * x;
  R f1, f2, f3, c;
  int i, j;
  if (x < (R)0.1) {
    f1 = (R)1.0 - x2 / (R)6.0 * ((R)1.0 - x2 / (R)20.0 * ((R)1.0 - x2 / (R)42.0 * ((R)1.0 - x2 / (R)72.0)));
    f2 = (R)0.5 - x2 / (R)24.0 * ((R)1.0 - x2 / (R)30.0 * ((R)1.0 - x2 / (R)56.0 * ((R)1.0 - x2 / (R)90.0)));
    f3 = (R)1.0 / (R)6.0 - x2 / (R)120.0 * ((R)1.0 - x2 / (R)42.0 * ((R)1.0 - x2 / (R)72.0 * ((R)1.0 - x2 / (R)110.0)));
  } else {
    const R h = CE_SIN((R)0.5 * x);
    f1 = CE_SIN(x) / x;
    f2 = (R)2.0 * h * h / x2;
    f3 = (x - CE_SIN(x)) / (x2 * x);
  }
  c = CE_COS(x);
  for (i = 0; i < 4; ++i) {
    for (j = 0; j < 4; ++j) phi[i][j] = (R)0.0;
  }
  phi[0][0] = (R)1.0; phi[0][1] = f1; phi[0][2] = f2; phi[0][3] = f3;
  phi[1][1] = c; phi[1][2] = f1; phi[1][3] = f2;
  phi[2][1] = -x * x * f1; phi[2][2] = c; phi[2][3] = f1;  /* −x·sin x */
  phi[3][3] = (R)1.0;
}

/* L̃ = (Φ̃ − βI)⁴·Õ⁻¹e4, Õ = [C; CΦ̃; CΦ̃²; CΦ̃³], β = e^{−ω_o·Ts} (Ackermann, adrc.hpp). */
static void N(scaled_gain)(R phi[4][4], R omega_o, R ts, R gain[4]) {
  R o[16], inv[16], row[4], next[4], l[4], mat[4][4], beta;
  int i, j, k;
  row[0] = (R)1.0; row[1] = row[2] = row[3] = (R)0.0;
  for (i = 0; i < 4; ++i) {
    for (j = 0; j < 4; ++j) o[i + 4 * j] = row[j];
    for (j = 0; j < 4; ++j) next[j] = (row[0] * phi[0][j] + row[2] * phi[2][j]) + (row[1] * phi[1][j] + row[3] * phi[3][j]);
    for (j = 0; j < 4; ++j) row[j] = next[j];
  }
  beta = CE_EXP(-omega_o * ts);
  for (i = 0; i < 4; ++i) {
    for (j = 0; j < 4; ++j) mat[i][j] = phi[i][j] - (i == j ? beta : (R)0.0);
  }
  N(inverse4)(o, inv);
  for (i = 0; i < 4; ++i) l[i] = inv[i + 12];  /* Õ⁻¹·e4, its last column */
  for (k = 0; k < 4; ++k) {
    for (i = 0; i < 4; ++i) next[i] = ((mat[i][0] * l[0] + mat[i][1] * l[1]) + mat[i][2] * l[2]) + mat[i][3] * l[3];
    for (i = 0; i < 4; ++i) l[i] = next[i];
  }
  for (i = 0; i < 4; ++i) gain[i] = l[i];
}

cats_status N(cats_adrc_init)(N(cats_adrc) * c, const N(cats_adrc_params) * p, const char** bad_param) {
  R wo, wc, w2, t;
  if (bad_param) *bad_param = 0;
  if (!c || !p) return CATS_ERR_NULL;
  CE_CHECK(N(ce_finite)(p->omega_c_rad_per_s) && p->omega_c_rad_per_s > 0, "omega_c_rad_per_s");
  CE_CHECK(N(ce_finite)(p->omega_o_rad_per_s) && p->omega_o_rad_per_s > 0, "omega_o_rad_per_s");
  CE_CHECK(N(ce_finite)(p->b0_mps3_per_v) && p->b0_mps3_per_v > 0, "b0_mps3_per_v");
  CE_CHECK(N(ce_finite)(p->model_spring_rad_per_s) && p->model_spring_rad_per_s >= 0, "model_spring_rad_per_s");
  CE_CHECK(N(ce_finite)(p->initial_position_m), "initial_position_m");
  CE_CHECK(p->discretisation == CATS_ADRC_EULER || p->discretisation == CATS_ADRC_ZOH, "discretisation");
  CE_CHECK(N(ce_finite)(p->sample_period_s) && p->sample_period_s > 0, "sample_period_s");
  /* the Euler ESO's poles are 1 − ω_o·Ts */
  CE_CHECK(p->discretisation != CATS_ADRC_EULER || p->omega_o_rad_per_s * p->sample_period_s < 2, "omega_o_rad_per_s");
  CE_CHECK(p->command_limit_v > 0, "command_limit_v");
  CE_CHECK(N(ce_range_ok)(&p->range), "range");
  c->p = *p;
  wo = p->omega_o_rad_per_s;
  wc = p->omega_c_rad_per_s;
  w2 = p->model_spring_rad_per_s * p->model_spring_rad_per_s;
  c->spring2 = w2;
  /* det(sI − (A − LC)) = (s + ω_o)⁴; (s + ω_c)³ */
  c->l[0] = (R)4.0 * wo;
  c->l[1] = (R)6.0 * wo * wo - w2;
  c->l[2] = (R)4.0 * wo * wo * wo - w2 * c->l[0];
  c->l[3] = wo * wo * wo * wo;
  c->k[0] = wc * wc * wc;
  c->k[1] = (R)3.0 * wc * wc;
  c->k[2] = (R)3.0 * wc;
  t = p->sample_period_s;
  c->d[0] = (R)1.0;
  c->d[1] = t;
  c->d[2] = t * t;
  c->d[3] = t * t * t;
  N(scaled_transition)(p->model_spring_rad_per_s, t, c->phi);
  N(scaled_gain)(c->phi, wo, t, c->gain);
  N(cats_adrc_reset)(c);
  return CATS_OK;
}

void N(cats_adrc_reset)(N(cats_adrc) * c) {
  c->m.z[0] = c->p.initial_position_m;
  c->m.z[1] = c->m.z[2] = c->m.z[3] = (R)0.0;  /* at rest, no disturbance known yet */
  c->u_last_v = (R)0.0;
  c->faults = 0u;
  c->fault_count = 0u;
}

/* u0 = r⃛ + k3(r̈ − z3) + k2(ṙ − z2) + k1(r − z1), u = (u0 − z4 + ω_m²·z2)/b0 */
static R N(adrc_u0)(const N(cats_adrc) * c, const N(cats_adrc_memory) * m, const N(cats_reference) * r) {
  const R* z = m->z;
  return r->j_mps3 + c->k[2] * (r->a_mps2 - z[2]) + c->k[1] * (r->v_mps - z[1]) + c->k[0] * (r->x_m - z[0]);
}

R N(cats_adrc_command)(const N(cats_adrc) * c, const N(cats_adrc_memory) * m, const N(cats_reference) * r) {
  return (N(adrc_u0)(c, m, r) - m->z[3] + c->spring2 * m->z[1]) / c->p.b0_mps3_per_v;
}

void N(cats_adrc_advance)(const N(cats_adrc) * c, const N(cats_adrc_memory) * m, const N(cats_measurement) * y,
                          R u_applied_v, N(cats_adrc_memory) * next) {
  const R* x = m->z;
  const R innovation = y->x_m - x[0];
  const R ts = c->p.sample_period_s;
  N(cats_adrc_memory) out;
  int i;
  if (c->p.discretisation == CATS_ADRC_EULER) {
    /* z += Ts·(A z + B u + L (y − z1)) */
    R dz[4];
    dz[0] = x[1] + c->l[0] * innovation;
    dz[1] = x[2] + c->l[1] * innovation;
    dz[2] = x[3] + c->p.b0_mps3_per_v * u_applied_v - c->spring2 * x[1] + c->l[2] * innovation;
    dz[3] = c->l[3] * innovation;
    for (i = 0; i < 4; ++i) out.z[i] = x[i] + ts * dz[i];
  } else {
    /* scaled: z̃_{k+1} = Φ̃ (z̃_k + w e4) − w e4 + L̃ (y_k − z1_k), w = b0·Ts³·u_k */
    const R* d = c->d;
    const R w = c->p.b0_mps3_per_v * d[3] * u_applied_v;
    R zs[4], nz[4];
    zs[0] = x[0];
    zs[1] = d[1] * x[1];
    zs[2] = d[2] * x[2];
    zs[3] = d[3] * x[3] + w;
    for (i = 0; i < 4; ++i) {
      nz[i] = (((c->phi[i][0] * zs[0] + c->phi[i][1] * zs[1]) + c->phi[i][2] * zs[2]) + c->phi[i][3] * zs[3]) +
              c->gain[i] * innovation;
    }
    nz[3] -= w;
    for (i = 0; i < 4; ++i) out.z[i] = nz[i] / d[i];
  }
  *next = out;
}

R N(cats_adrc_update)(const N(cats_adrc) * c, const N(cats_adrc_memory) * m, const N(cats_measurement) * y,
                      const N(cats_reference) * r, N(cats_adrc_memory) * next) {
  const R u = N(ce_limit)(N(cats_adrc_command)(c, m, r), c->p.command_limit_v);
  N(cats_adrc_advance)(c, m, y, u, next);
  return u;
}

R N(cats_adrc_step)(N(cats_adrc) * c, const N(cats_measurement) * y, const N(cats_reference) * r) {
  N(cats_adrc_memory) next;
  R u;
  /* the ESO reads the displacement only */
  if (!N(ce_finite)(y->x_m) || !N(ce_finite)(r->x_m) || !N(ce_finite)(r->v_mps) || !N(ce_finite)(r->a_mps2) ||
      !N(ce_finite)(r->j_mps3)) {
    CE_REJECT(c, CATS_FAULT_NOT_FINITE);
  }
  if (!N(ce_within)(y->x_m, c->p.range.x_min_m, c->p.range.x_max_m)) CE_REJECT(c, CATS_FAULT_RANGE);
  u = N(cats_adrc_update)(c, &c->m, y, r, &next);
  if (!N(ce_finite)(u)) CE_REJECT(c, CATS_FAULT_COMMAND);
  c->m = next;
  c->u_last_v = u;
  return u;
}

void N(cats_adrc_start)(N(cats_adrc) * c, R u_v, const N(cats_measurement) * y, const N(cats_reference) * r) {
  /* Bumpless: the observer on the measured position and velocity, no acceleration, and the
   * disturbance estimate z4 that makes the law give u_v: z4 = u0 + ω_m²·z2 − b0·u_v. */
  const R u = N(ce_limit)(u_v, c->p.command_limit_v);
  N(cats_adrc_reset)(c);
  c->u_last_v = u;
  if (!N(ce_finite)(y->x_m) || !N(ce_finite)(y->v_mps)) return;
  c->m.z[0] = y->x_m;
  c->m.z[1] = y->v_mps;
  c->m.z[2] = (R)0.0;
  c->m.z[3] = N(adrc_u0)(c, &c->m, r) + c->spring2 * c->m.z[1] - c->p.b0_mps3_per_v * u;
  if (!N(ce_finite)(c->m.z[3])) c->m.z[3] = (R)0.0;
}

#include "common_end.inc"
