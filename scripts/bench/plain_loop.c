/* The reference loop of `hsim bench` in C, for timing hsim as a whole process against a plain
 * loop of the same equations (docs/performance.md): the point-mass equations (docs/model.md
 * (6.1)-(6.2)) of scenarios/pm_no_obstacle.toml, RK4 at STEPS_PER_PERIOD steps per dither period
 * (default 32) for T_FINAL seconds (default 1500: 7,639,438 steps), from the engine's start.
 *
 * Every step of the loop takes the same path: the dither's sin and cos at the stages t, t + h/2
 * and t + h are carried from stage to stage by an exact rotation by w h / 2, anchored again with
 * one sin/cos of the grid time i h every 1024 steps. No float comparison decides the path. The last step, which ends at T_FINAL and may be shorter, is taken after the loop with
 * its own sin/cos; a grid point closer to T_FINAL than 1e-9 h is not stopped at (the engine's
 * rule).
 *
 *   gcc -O2 -o plain_loop scripts/bench/plain_loop.c -lm && ./plain_loop 1500 32
 */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>

static const double W = 1000.0, WBAR = 1.0, A = 0.01, K = 0.002, TX = 3.0, TY = 0.0;

static inline void flow(double s, double c, const double *x, double *o) {
  double j = (x[0] - TX) * (x[0] - TX) + (x[1] - TY) * (x[1] - TY);
  double g = 2.0 / A * j;
  o[0] = A * W * c - K * x[2];
  o[1] = -A * W * s - K * x[3];
  o[2] = -WBAR * (x[2] - g * s);
  o[3] = -WBAR * (x[3] - g * c);
}

/* One RK4 step of size h; (s, c) at the step's start, (sm, cm) at its middle, (se, ce) at its
 * end. */
static inline void rk4(double *x, double h, double s, double c, double sm, double cm, double se,
                       double ce) {
  double k1[4], k2[4], k3[4], k4[4], y[4], half = 0.5 * h;
  flow(s, c, x, k1);
  for (int m = 0; m < 4; m++) y[m] = x[m] + half * k1[m];
  flow(sm, cm, y, k2);
  for (int m = 0; m < 4; m++) y[m] = x[m] + half * k2[m];
  flow(sm, cm, y, k3);
  for (int m = 0; m < 4; m++) y[m] = x[m] + h * k3[m];
  flow(se, ce, y, k4);
  for (int m = 0; m < 4; m++) x[m] += h / 6.0 * (k1[m] + 2.0 * (k2[m] + k3[m]) + k4[m]);
}

int main(int argc, char **argv) {
  double t_final = argc > 1 ? atof(argv[1]) : 1500.0;
  int per = argc > 2 ? atoi(argv[2]) : 32;
  if (!(t_final > 0.0) || per < 1) {
    fprintf(stderr, "usage: plain_loop [T_FINAL > 0] [STEPS_PER_PERIOD >= 1]\n");
    return 2;
  }
  const double h = 2.0 * M_PI / W / per;
  double x[4] = {-0.5, 0.5 + A, 0.0, 0.0};
  uint64_t n = (uint64_t)fmax(1.0, ceil((t_final - 1e-9 * h) / h));
  double hs = sin(0.5 * W * h), hc = cos(0.5 * W * h);
  double s = 0.0, c = 1.0;
  for (uint64_t i = 0; i + 1 < n; i++) {
    if (i % 1024 == 0) { double t = (double)i * h; s = sin(W * t); c = cos(W * t); }
    double sm = s * hc + c * hs, cm = c * hc - s * hs;
    double se = sm * hc + cm * hs, ce = cm * hc - sm * hs;
    rk4(x, h, s, c, sm, cm, se, ce);
    s = se; c = ce;
  }
  double t = (double)(n - 1) * h, last = t_final - t, tm = t + 0.5 * last;
  rk4(x, last, sin(W * t), cos(W * t), sin(W * tm), cos(W * tm), sin(W * t_final),
      cos(W * t_final));
  printf("%llu steps, x = %.9f %.9f %.9f %.9f\n", (unsigned long long)n, x[0], x[1], x[2], x[3]);
  return 0;
}
