/* 04: the embedded controller in C (cats_embedded, docs/embedded.md), in closed loop with a small
 * model of the reduced plant, eq. (1)-(8), written here: init once, a bumpless start, then one
 * step per 1 ms sample, with one bad (NaN) sample at t = 1.5 s that the step rejects. The load
 * torque is 3.5 MN·m, then rises at 1 MN·m/s from t = 1 s. Returns 1 unless |e| stays within the paper's
 * 0.05 mm after 0.3 s and exactly one sample was rejected. */
#include <math.h>
#include <stdio.h>

#include "cats_embedded/cats_embedded.h"

int main(void) {
  const double ts = 1e-3, dt = 1e-6; /* the controller's period; the plant model's Euler step */
  cats_dobapc_params_d p;
  cats_dobapc_d c;
  const char* bad = 0;
  cats_dobapc_default_params_d(&p); /* Table 1 and 2, zoh */
  p.sample_period_s = ts;
  if (cats_dobapc_init_d(&c, &p, &bad) != CATS_OK) {
    fprintf(stderr, "init: bad parameter %s\n", bad);
    return 1;
  }
  {
    const cats_reduced_model_d* m = &p.model;
    const double A = m->piston_area_m2, L = m->lever_arm_m, J = m->inertia_kg_m2;
    double x = 0.0, v = 0.0, p1 = m->passive_pressure_pa + 3.5e6 / (2.0 * A * L); /* at rest under 3.5 MN·m */
    double u = 0.0, worst_e = 0.0;
    const cats_reference_d r = {0.0, 0.0, 0.0, 0.0};
    long k, i;
    for (k = 0; k < 3000; ++k) {
      const double t = (double)k * ts;
      cats_measurement_d y;
      y.x_m = x;
      y.v_mps = v;
      y.p1_pa = p1;
      y.p2_pa = m->passive_pressure_pa;
      if (k == 1500) y.p1_pa = NAN; /* a broken pressure reading: the step holds the last command */
      if (k == 0) cats_dobapc_start_d(&c, 0.0, &y, &r); /* bumpless: the valve is at 0 V now */
      u = cats_dobapc_step_d(&c, &y, &r);
      if (t >= 0.3 && fabs(x) > worst_e) worst_e = fabs(x);
      for (i = 0; i < 1000; ++i) { /* the plant over one sample, u held */
        const double ti = t + (double)i * dt;
        const double torque = ti < 1.0 ? 3.5e6 : 3.5e6 + 1e6 * (ti - 1.0);
        const double drop = u >= 0.0 ? m->supply_pressure_pa - p1 : p1 - m->tank_pressure_pa;
        const double q = m->valve_gain_m3_per_s_v_sqrt_pa * u * sqrt(drop > 0.0 ? drop : 0.0);
        const double h = (m->initial_volume_m3 + A * x) / m->bulk_modulus_pa;
        const double a = 2.0 * A * L * L / J * (p1 - m->passive_pressure_pa) - L / J * torque;
        const double dp1 = (-A * v - m->leakage_m3_per_s_pa * p1 + 0.5 * q) / h;
        x += dt * v;
        v += dt * a;
        p1 += dt * dp1;
      }
    }
    printf("max |e| after 0.3 s: %.3g mm; rejected samples: %lu (faults 0x%x)\n", worst_e * 1e3, c.fault_count,
           c.faults);
    return worst_e < 5e-5 && c.fault_count == 1u && c.faults == CATS_FAULT_NOT_FINITE ? 0 : 1;
  }
}
