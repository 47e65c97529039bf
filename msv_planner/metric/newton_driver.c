/* Batched damped-Newton solver of the eliminated multiple-shooting problem (eq. EM).
 *
 * Appended by msv_planner/metric/newton.py to the CasADi-generated C code of two step functions
 *   step_val (z, p) -> phi                       z = [q_k, q_{k+1}] (2n), p = [eps, reg, M]
 *   step_hes (z, p) -> phi, dphi/dz, d2phi/dz2   (dense, column-major)
 * and, for two-joint planar arms (MSV_SCREEN_RULE defined), screen_val and screen_hes: the same terms
 * with a coarser quadrature along each step, used by the screening problems (rule = 1 in msv_solve),
 * and compiled into one shared library. With MSV_LANES defined, the source also holds their lane copies
 * (vstep_val, vstep_hes, ...; msv_planner/metric/lanes.py), which evaluate MSV_LANES steps per call in
 * vector registers, and msv_step_terms feeds them the steps of a path in chunks. The objective of one problem is J(x) = sum_k phi(q_k, q_{k+1})
 * over the M steps of a path whose ends q_0, q_M are fixed; the unknowns are the interior nodes, so
 * the Hessian is block tridiagonal ((M-1) blocks of n x n) and a Newton step is a block Cholesky
 * sweep, O(M n^3). Levenberg-Marquardt damping (lambda times the mean diagonal; raised until the
 * block Cholesky succeeds, lowered after full steps) keeps every step a descent step, and a
 * backtracking (Armijo) line search on the value alone accepts it. A stage has converged when the
 * Newton decrement falls below ftol * J, or when J moved by less than 1e-6 J in ten iterations (a
 * kink of the nearly non-smooth last stages); it also ends when the damped direction no longer
 * decreases J. Stages of a
 * continuation (eps, reg) run in sequence from the previous stage's solution. Nodes are projected
 * onto [lower, upper] (joint limits; +-inf where none).
 */

#include <math.h>
#include <stdlib.h>
#include <string.h>

#ifndef MSV_N
#error "MSV_N (the system's number of coordinates) must be defined before the driver"
#endif
#define MSV_NN (MSV_N * MSV_N)

typedef int (*msv_step_fn)(const casadi_real** arg, casadi_real** res, casadi_int* iw,
                           casadi_real* w, int mem);
typedef int (*msv_work_fn)(casadi_int* sz_arg, casadi_int* sz_res, casadi_int* sz_iw,
                           casadi_int* sz_w);
#ifdef MSV_LANES
typedef int (*msv_lane_fn)(const msv_v** arg, msv_v** res);
#endif

typedef struct {
  casadi_int sz_arg, sz_res, sz_iw, sz_w;
  casadi_int* iw;
  casadi_real* w;
  const casadi_real* arg[16];
  casadi_real* res[16];
  msv_step_fn val, hes; /* the step functions of the rule in use */
#ifdef MSV_LANES
  msv_lane_fn vval, vhes; /* their lane copies (lanes.py): MSV_LANES steps per call */
#endif
} msv_work;

static void msv_work_init(msv_work* k, int rule) {
  casadi_int a, r, i, w, f;
#ifdef MSV_SCREEN_RULE
  msv_work_fn sizes[4] = {step_val_work, step_hes_work, screen_val_work, screen_hes_work};
  int count = 4;
  k->val = rule ? screen_val : step_val;
  k->hes = rule ? screen_hes : step_hes;
#ifdef MSV_LANES
  k->vval = rule ? vscreen_val : vstep_val;
  k->vhes = rule ? vscreen_hes : vstep_hes;
#endif
#else
  msv_work_fn sizes[2] = {step_val_work, step_hes_work};
  int count = 2;
  (void)rule; /* one rule (free bodies: F is constant along a step; other arms) */
  k->val = step_val;
  k->hes = step_hes;
#ifdef MSV_LANES
  k->vval = vstep_val;
  k->vhes = vstep_hes;
#endif
#endif
  k->sz_arg = k->sz_res = k->sz_iw = k->sz_w = 0;
  for (f = 0; f < count; ++f) {
    sizes[f](&a, &r, &i, &w);
    if (i > k->sz_iw) k->sz_iw = i;
    if (w > k->sz_w) k->sz_w = w;
  }
  k->iw = (casadi_int*)malloc(sizeof(casadi_int) * (k->sz_iw + 1));
  k->w = (casadi_real*)malloc(sizeof(casadi_real) * (k->sz_w + 1));
}

static void msv_work_free(msv_work* k) {
  free(k->iw);
  free(k->w);
}

#ifdef MSV_LANES
#define MSV_CHUNK MSV_LANES
#else
#define MSV_CHUNK 1
#endif

/* phi of the steps s0 .. s0 + count - 1 of a path (count <= MSV_CHUNK) into vals[l]; with grads,
 * also dphi/dz into grads + l * 2n and d2phi/dz2 (column-major) into hess + l * 4n^2. With lanes,
 * one call of the lane copy (unused lanes repeat step s0 and are dropped). */
static void msv_step_terms(msv_work* k, const double* path, int s0, int count, const double* p,
                           double* vals, double* grads, double* hess) {
  const int n = MSV_N, nn = 2 * MSV_N;
#ifdef MSV_LANES
  msv_v zv[2 * MSV_N], pv[3], vv[1], gv[2 * MSV_N], hv[4 * MSV_NN];
  const msv_v* arg[2] = {zv, pv};
  msv_v* res[3] = {vv, gv, hv};
  int i, l;
  for (l = 0; l < MSV_LANES; ++l) {
    const double* z = path + (s0 + (l < count ? l : 0)) * n;
    for (i = 0; i < nn; ++i) zv[i][l] = z[i];
  }
  for (i = 0; i < 3; ++i) pv[i] = MSV_C(p[i]);
  if (!grads) {
    k->vval(arg, res);
    for (l = 0; l < count; ++l) vals[l] = vv[0][l];
    return;
  }
  k->vhes(arg, res);
  for (l = 0; l < count; ++l) {
    vals[l] = vv[0][l];
    for (i = 0; i < nn; ++i) grads[l * nn + i] = gv[i][l];
    for (i = 0; i < nn * nn; ++i) hess[l * nn * nn + i] = hv[i][l];
  }
#else
  int l;
  for (l = 0; l < count; ++l) {
    k->arg[0] = path + (s0 + l) * n;
    k->arg[1] = p;
    k->res[0] = vals + l;
    if (!grads) {
      k->val(k->arg, k->res, k->iw, k->w, 0);
    } else {
      k->res[1] = grads + l * nn;
      k->res[2] = hess + l * nn * nn;
      k->hes(k->arg, k->res, k->iw, k->w, 0);
    }
  }
#endif
}

/* J of a path (M+1, n); with derivatives: the gradient g (M-1, n), diagonal blocks D (M-1, n, n)
 * and upper blocks C (M-2, n, n), C[i] = d2J / dx_i dx_{i+1} (row-major blocks). action: J is the
 * sum of the step terms' square roots, l = sqrt(phi) (p: reg = 0, M = 1, so l = L / s), not of phi. */
static double msv_eval(msv_work* k, const double* path, int M, const double* p, int action,
                       double* g, double* D, double* C) {
  const int n = MSV_N, nn = 2 * MSV_N;
  double J = 0.0, vals[MSV_CHUNK], grads[MSV_CHUNK * 2 * MSV_N], hess[MSV_CHUNK * 4 * MSV_NN];
  int m = M - 1, s, s0, i, j, l, count;
  if (g) {
    memset(g, 0, sizeof(double) * m * n);
    memset(D, 0, sizeof(double) * m * n * n);
  }
  for (s0 = 0; s0 < M; s0 += MSV_CHUNK) {
    count = M - s0 < MSV_CHUNK ? M - s0 : MSV_CHUNK;
    msv_step_terms(k, path, s0, count, p, vals, g ? grads : NULL, hess);
    for (l = 0; l < count; ++l) {
      double val = vals[l], *grad = grads + l * nn, *hes = hess + l * nn * nn;
      s = s0 + l;
      if (!g) {
        if (action) val = sqrt(fmax(val, 0.0));
      } else {
        if (action) { /* dl = dphi / 2l, d2l = d2phi / 2l - dphi dphi^T / 4l^3 */
          double root = sqrt(fmax(val, 1e-300));
          for (i = 0; i < nn; ++i)
            for (j = 0; j < nn; ++j)
              hes[j * nn + i] =
                  hes[j * nn + i] / (2.0 * root) - grad[i] * grad[j] / (4.0 * root * root * root);
          for (i = 0; i < nn; ++i) grad[i] /= 2.0 * root;
          val = root;
        }
        /* node s is interior index s-1, node s+1 is interior index s */
        if (s >= 1) {
          for (i = 0; i < n; ++i) {
            g[(s - 1) * n + i] += grad[i];
            for (j = 0; j < n; ++j) D[((s - 1) * n + i) * n + j] += hes[j * nn + i];
          }
        }
        if (s + 1 <= m) {
          for (i = 0; i < n; ++i) {
            g[s * n + i] += grad[n + i];
            for (j = 0; j < n; ++j) D[(s * n + i) * n + j] += hes[(n + j) * nn + n + i];
          }
        }
        if (s >= 1 && s + 1 <= m) {
          for (i = 0; i < n; ++i)
            for (j = 0; j < n; ++j) C[((s - 1) * n + i) * n + j] = hes[(n + j) * nn + i];
        }
      }
      if (!isfinite(val)) return INFINITY;
      J += val;
    }
  }
  return J;
}

/* In-place lower Cholesky of a row-major n x n block (reads and writes the lower triangle only), its
 * diagonal stored inverted (the solves multiply instead of dividing); 0 on success. */
static int msv_chol(double* A) {
  const int n = MSV_N;
  int i, j, l;
  for (j = 0; j < n; ++j) {
    double s = A[j * n + j];
    for (l = 0; l < j; ++l) s -= A[j * n + l] * A[j * n + l];
    if (!(s > 0.0) || !isfinite(s)) return 1;
    s = 1.0 / sqrt(s);
    A[j * n + j] = s;
    for (i = j + 1; i < n; ++i) {
      double t = A[i * n + j];
      for (l = 0; l < j; ++l) t -= A[i * n + l] * A[j * n + l];
      A[i * n + j] = t * s;
    }
  }
  return 0;
}

/* x <- L^-1 x and x <- L^-T x for a lower-triangular block L of msv_chol (inverted diagonal). */
static void msv_lsolve(const double* L, double* x) {
  const int n = MSV_N;
  int i, l;
  for (i = 0; i < n; ++i) {
    double t = x[i];
    for (l = 0; l < i; ++l) t -= L[i * n + l] * x[l];
    x[i] = t * L[i * n + i];
  }
}
static void msv_ltsolve(const double* L, double* x) {
  const int n = MSV_N;
  int i, l;
  for (i = n - 1; i >= 0; --i) {
    double t = x[i];
    for (l = i + 1; l < n; ++l) t -= L[l * n + i] * x[l];
    x[i] = t * L[i * n + i];
  }
}

/* Solve (H + shift I) d = -g for the block-tridiagonal H = (D, C); L and X are work blocks. */
static int msv_newton_step(const double* D, const double* C, const double* g, double shift, int m,
                           double* L, double* X, double* d) {
  const int n = MSV_N, nn = MSV_NN;
  int i, r, c, l;
  for (i = 0; i < m; ++i) { /* factorise block i, then the forward solve of its rows */
    double* Li = L + i * nn;
    double* y = d + i * n;
    const double* Xp = i > 0 ? X + (i - 1) * nn : X; /* read only when i > 0 */
    for (r = 0; r < n; ++r) { /* S = D_i + shift - X_{i-1}^T X_{i-1}, lower triangle (what msv_chol reads) */
      for (c = 0; c <= r; ++c) {
        double t = D[i * nn + r * n + c];
        if (i > 0)
          for (l = 0; l < n; ++l) t -= Xp[l * n + r] * Xp[l * n + c];
        Li[r * n + c] = t;
      }
      Li[r * n + r] += shift;
    }
    if (msv_chol(Li)) return 1;
    if (i + 1 < m) { /* X_i = L_i^-1 C_i: forward substitution on whole rows */
      double* Xi = X + i * nn;
      const double* Ci = C + i * nn;
      for (r = 0; r < n; ++r) {
        for (c = 0; c < n; ++c) {
          double t = Ci[r * n + c];
          for (l = 0; l < r; ++l) t -= Li[r * n + l] * Xi[l * n + c];
          Xi[r * n + c] = t * Li[r * n + r];
        }
      }
    }
    for (r = 0; r < n; ++r) { /* y_i = L_i^-1 (-g_i - X_{i-1}^T y_{i-1}) */
      double t = -g[i * n + r];
      if (i > 0)
        for (l = 0; l < n; ++l) t -= Xp[l * n + r] * d[(i - 1) * n + l];
      y[r] = t;
    }
    msv_lsolve(Li, y);
  }
  for (i = m - 1; i >= 0; --i) { /* backward: x_i = L_i^-T (y_i - X_i x_{i+1}) */
    double* y = d + i * n;
    if (i + 1 < m) {
      const double* Xi = X + i * nn;
      const double* xn = d + (i + 1) * n;
      for (r = 0; r < n; ++r)
        for (l = 0; l < n; ++l) y[r] -= Xi[r * n + l] * xn[l];
    }
    msv_ltsolve(L + i * nn, y);
  }
  for (i = 0; i < m * n; ++i)
    if (!isfinite(d[i])) return 1;
  return 0;
}

/* d^T H d for the block-tridiagonal H. */
static double msv_quadratic(const double* D, const double* C, const double* d, int m) {
  const int n = MSV_N, nn = MSV_NN;
  double q = 0.0;
  int i, r, c;
  for (i = 0; i < m; ++i) {
    for (r = 0; r < n; ++r)
      for (c = 0; c < n; ++c) q += d[i * n + r] * D[i * nn + r * n + c] * d[i * n + c];
    if (i + 1 < m)
      for (r = 0; r < n; ++r)
        for (c = 0; c < n; ++c) q += 2.0 * d[i * n + r] * C[i * nn + r * n + c] * d[(i + 1) * n + c];
  }
  return q;
}

/* trial = x + alpha d on the interior nodes, projected onto [lower, upper]; ends copied. */
static void msv_trial(const double* x, const double* d, double alpha, int M, const double* lower,
                      const double* upper, double* trial) {
  const int n = MSV_N;
  int i, r, size = (M - 1) * n;
  memcpy(trial, x, sizeof(double) * n);
  memcpy(trial + M * n, x + M * n, sizeof(double) * n);
  for (i = 0; i < size; i += n)
    for (r = 0; r < n; ++r) {
      double v = x[n + i + r] + alpha * d[i + r];
      if (v < lower[r]) v = lower[r];
      if (v > upper[r]) v = upper[r];
      trial[n + i + r] = v;
    }
}

/* Solve B problems. paths (B, M+1, n): initial guesses in, solutions out (ends untouched).
 * rule: 0 the step functions, 1 the screening ones (two-joint planar arms; the same as 0 for the others).
 * scale (B): the smoothing reference s_ref of each problem (eps = eps_rel * s_ref).
 * Stage s: eps_rel[s], reg[s], at most maxit[s] iterations, until the Newton decrement is below
 * ftol[s] * J. action: minimise the action sum_k L_k / s instead of the energy (the regulariser
 * off): at a fixed M its minimiser may space the step sweeps unequally. prior_eps > 0: the input paths
 * are already the solutions of a stage (prior_eps, prior_reg), the history of the predictor that
 * starts each stage from the last two stages' solutions extrapolated in eps (same reg). Outputs
 * per problem: converged (1 when the last stage met its tolerance), iterations (all stages),
 * energy (J at the end). */
int msv_solve(int B, int M, int n_in, int rule, int action, double* paths, const double* scale, int nstages,
              const double* eps_rel, const double* reg, const int* maxit, const double* lower,
              const double* upper, const double* ftol, double prior_eps, double prior_reg,
              int* converged, int* iterations, double* energy) {
  const int n = MSV_N, nn = MSV_NN;
  int m = M - 1, size = m * n, b, s, it, i;
  if (n_in != MSV_N || M < 2) return -1;
  msv_work k;
  msv_work_init(&k, rule);
  double* g = (double*)malloc(sizeof(double) * size);
  double* D = (double*)malloc(sizeof(double) * m * nn);
  double* C = (double*)malloc(sizeof(double) * (m > 1 ? m - 1 : 1) * nn);
  double* L = (double*)malloc(sizeof(double) * m * nn);
  double* X = (double*)malloc(sizeof(double) * m * nn);
  double* d = (double*)malloc(sizeof(double) * size);
  double* trial = (double*)malloc(sizeof(double) * (M + 1) * n);
  double* older = (double*)malloc(sizeof(double) * (M + 1) * n); /* the stage before last's x */
  double* last = (double*)malloc(sizeof(double) * (M + 1) * n);  /* the last stage's x */
  for (b = 0; b < B; ++b) {
    double* x = paths + (size_t)b * (M + 1) * n;
    int total = 0, ok = 0, solved = 0; /* stage solutions in older / last (at most 2) */
    double J = INFINITY, lambda = 1e-6, solved_eps[2] = {0.0, 0.0}, solved_reg[2] = {0.0, 0.0};
    if (prior_eps > 0.0 && !action) { /* the input paths are the stationary points of a stage */
      memcpy(last, x, sizeof(double) * (M + 1) * n);
      solved_eps[1] = prior_eps * scale[b], solved_reg[1] = prior_reg, solved = 1;
    }
    for (s = 0; s < nstages; ++s) {
      double p[3] = {eps_rel[s] * scale[b], action ? 0.0 : reg[s], action ? 1.0 : (double)M};
      ok = 0;
      if (solved == 2 && solved_reg[0] == p[1] && solved_reg[1] == p[1]) {
        /* predictor: a stationary point's smoothed kinks (f = s eps / sqrt(1 - s^2)) move
         * linearly in eps, so extrapolate the last two stages' solutions to this eps (kept when
         * J is lower there: fewer Newton iterations in the sharp stages) */
        double ratio = (p[0] - solved_eps[1]) / (solved_eps[1] - solved_eps[0]);
        if (ratio > 0.0 && ratio <= 1.0) {
          for (i = 0; i < size; ++i) d[i] = last[n + i] - older[n + i];
          msv_trial(last, d, ratio, M, lower, upper, trial);
          if (msv_eval(&k, trial, M, p, action, NULL, NULL, NULL) <
              msv_eval(&k, x, M, p, action, NULL, NULL, NULL))
            memcpy(x, trial, sizeof(double) * (M + 1) * n);
        }
      }
      J = msv_eval(&k, x, M, p, action, g, D, C);
      if (!isfinite(J)) break;
      double stalled = J; /* J ten iterations ago: a stage whose J no longer moves has converged */
      for (it = 0; it < maxit[s]; ++it) {
        double mean = 0.0, pred, Jt;
        if (it > 0 && it % 10 == 0) {
          if (stalled - J <= 1e-6 * fabs(J)) {
            ok = 1;
            break;
          }
          stalled = J;
        }
        for (i = 0; i < m; ++i) {
          int r;
          for (r = 0; r < n; ++r) mean += fabs(D[i * nn + r * n + r]);
        }
        mean = mean / size + 1e-300;
        while (msv_newton_step(D, C, g, lambda * mean, m, L, X, d)) {
          lambda *= 10.0;
          if (lambda > 1e12) break;
        }
        if (lambda > 1e12) break;
        pred = 0.0;
        for (i = 0; i < size; ++i) pred -= g[i] * d[i];
        pred -= 0.5 * msv_quadratic(D, C, d, m);
        if (pred <= ftol[s] * fabs(J)) { /* Newton decrement below tolerance: converged */
          ok = 1;
          break;
        }
        {
          double alpha = 1.0, slope = 0.0;
          int tries;
          for (i = 0; i < size; ++i) slope += g[i] * d[i];
          for (tries = 0; tries < 30; ++tries) {
            msv_trial(x, d, alpha, M, lower, upper, trial);
            Jt = msv_eval(&k, trial, M, p, action, NULL, NULL, NULL);
            if (Jt <= J + 1e-4 * alpha * slope) break;
            alpha *= 0.5;
          }
          if (!(Jt < J)) { /* no decrease along the damped Newton direction: stop this stage */
            ok = (pred <= 1e3 * ftol[s] * fabs(J));
            break;
          }
          {
            double decrease = J - Jt;
            memcpy(x, trial, sizeof(double) * (M + 1) * n);
            J = msv_eval(&k, x, M, p, action, g, D, C);
            if (alpha == 1.0) lambda = fmax(lambda / 10.0, 1e-12);
            else lambda = fmin(lambda * 4.0, 1e6);
            if (decrease <= 1e-3 * ftol[s] * fabs(J)) { ok = 1; break; }
          }
        }
      }
      total += it;
      lambda = fmin(lambda, 1e-4); /* a new stage starts with little damping */
      { /* this stage's solution becomes the last, the last the older */
        double* t = older;
        older = last, last = t;
        memcpy(last, x, sizeof(double) * (M + 1) * n);
        solved_eps[0] = solved_eps[1], solved_reg[0] = solved_reg[1];
        solved_eps[1] = p[0], solved_reg[1] = p[1];
        solved = solved < 2 ? solved + 1 : 2;
      }
    }
    converged[b] = ok;
    iterations[b] = total;
    energy[b] = J;
  }
  msv_work_free(&k);
  free(g);
  free(D);
  free(C);
  free(L);
  free(X);
  free(d);
  free(trial);
  free(older);
  free(last);
  return 0;
}

/* The action sum_k L_k / s of each path (B, M+1, n): the step values with the smoothing at
 * eps = 1e-150 (eps^2 is still a normal double, so no 0/0; the error is about eps per edge, so a
 * path that does not move has action 0 to round-off) and no regulariser, where phi = (L / s)^2.
 */
int msv_actions(int B, int M, int n_in, const double* paths, double* actions) {
  msv_work k;
  const double p[3] = {1e-150, 0.0, 1.0};
  int b;
  if (n_in != MSV_N || M < 1) return -1;
  msv_work_init(&k, 0);
  for (b = 0; b < B; ++b)
    actions[b] = msv_eval(&k, paths + (size_t)b * (M + 1) * MSV_N, M, p, 1, NULL, NULL, NULL);
  msv_work_free(&k);
  return 0;
}
