/* The ASM's adaptive explicit midpoint flow (hopper_asm/asm.py, midpoint_flow) in C:
 * dw/dt = -U'(w) a + eps over dt s. The same operations in the same order as the Python
 * it stands in for (Horner's rule from the highest coefficient, min() as comparisons),
 * built without fused multiply-adds (-ffp-contract=off): the same bits (tested).
 *
 * params: n_du, n_d2u, stiff_relax, step_stiffness, max_move, max_substeps, then the n_du
 * coefficients of U' and the n_d2u of U'' (lowest power first), as doubles.
 * Returns 0: the period done; 1: the rest of it so stiff that omega relaxes onto the rest
 * point ahead (the caller solves for it); -1: not done in max_substeps. *w_out: omega. */
#include <math.h>

static double horner(const double *c, int n, double x) {
  double acc = c[n - 1];
  for (int i = n - 2; i >= 0; --i) acc = acc * x + c[i];
  return acc;
}

int hopper_asm_flow(const double *params, double w, double a, double eps, double dt,
                    double *w_out) {
  const int n_du = (int)params[0], n_d2u = (int)params[1];
  const double stiff_relax = params[2], step_stiffness = params[3], max_move = params[4];
  const long max_substeps = (long)params[5];
  const double *du = params + 6, *d2u = params + 6 + n_du;
  double t = 0.0;
  for (long k = 0; k < max_substeps; ++k) {
    if (t >= dt) {
      *w_out = w;
      return 0;
    }
    const double c = horner(d2u, n_d2u, w);
    const double stiffness = a * fabs(c) + 1e-12;
    if (stiffness * (dt - t) > stiff_relax) {
      *w_out = w;
      return 1;
    }
    double g = horner(du, n_du, w);
    const double f = -g * a + eps;
    double h = dt - t;
    double x = step_stiffness / stiffness;
    if (x < h) h = x;
    x = max_move / (fabs(f) + 1e-12);
    if (x < h) h = x;
    const double mid = w + 0.5 * h * f;
    g = horner(du, n_du, mid);
    w = w + h * (-g * a + eps);
    t += h;
  }
  *w_out = w;
  return -1;
}
