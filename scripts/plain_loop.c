/* The plain loop of the performance issue, for a side-by-side baseline (docs/performance.md,
 * "Against the issue's own baseline, side by side"): the point-mass equations (docs/model.md
 * (6.1)-(6.2)) of scenarios/pm_no_obstacle.toml with RK4 at 32 steps per dither period for
 * 1500 s (7,639,438 steps), the dither's sin and cos rotated by w h / 2 from stage to stage and
 * anchored with one sin/cos every 1024 steps, and no obstacle logic.
 *
 *   gcc -O3 -o plain_loop scripts/plain_loop.c -lm && time ./plain_loop
 */
#include <math.h>
#include <stdio.h>
#include <stdint.h>
static void f(double s, double c, const double *x, double *o) {
  const double w = 1000.0, wbar = 1.0, a = 0.01, k = 0.002, tx = 3.0, ty = 0.0;
  double j = (x[0] - tx) * (x[0] - tx) + (x[1] - ty) * (x[1] - ty);
  double g = 2.0 / a * j;
  o[0] = a * w * c - k * x[2];
  o[1] = -a * w * s - k * x[3];
  o[2] = -wbar * (x[2] - g * s);
  o[3] = -wbar * (x[3] - g * c);
}
int main(void) {
  const double w = 1000.0, a = 0.01, t_final = 1500.0;
  const double h = 2.0 * M_PI / w / 32.0;
  double x[4] = {-0.5, 0.5 + a, 0.0, 0.0};
  uint64_t n = (uint64_t)ceil(t_final / h);
  double hs = sin(0.5 * w * h), hc = cos(0.5 * w * h);
  double s = 0.0, c = 1.0;
  for (uint64_t i = 0; i < n; i++) {
    double t = (double)i * h;
    double te = (double)(i + 1) * h; if (te > t_final) te = t_final;
    double hh = te - t, half = 0.5 * hh;
    int full = hh == h;
    if (i % 1024 == 0 || !full) { s = sin(w * t); c = cos(w * t); }
    double sm, cm, se, ce;
    if (full) {
      sm = s * hc + c * hs; cm = c * hc - s * hs;
      se = sm * hc + cm * hs; ce = cm * hc - sm * hs;
    } else {
      sm = sin(w * (t + half)); cm = cos(w * (t + half));
      se = sin(w * (t + hh)); ce = cos(w * (t + hh));
    }
    double k1[4], k2[4], k3[4], k4[4], y[4];
    f(s, c, x, k1);
    for (int m = 0; m < 4; m++) y[m] = x[m] + half * k1[m];
    f(sm, cm, y, k2);
    for (int m = 0; m < 4; m++) y[m] = x[m] + half * k2[m];
    f(sm, cm, y, k3);
    for (int m = 0; m < 4; m++) y[m] = x[m] + hh * k3[m];
    f(se, ce, y, k4);
    for (int m = 0; m < 4; m++) x[m] += hh / 6.0 * (k1[m] + 2.0 * (k2[m] + k3[m]) + k4[m]);
    s = se; c = ce;
  }
  printf("%llu steps, x = %.9f %.9f %.9f %.9f\n", (unsigned long long)n, x[0], x[1], x[2], x[3]);
  return 0;
}
