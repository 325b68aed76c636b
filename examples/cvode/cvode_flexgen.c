/*
 * cvode_flexgen.c - integrate a flexgen model with SUNDIALS CVODE (BDF),
 * using the generated C API only: <v>_rhs for x' = f(t, x, u, p), and
 * either the generated dense Jacobian (<v>_jac, or <v>_linearize for a
 * variant with compressed-column Jacobians) with CVODE's dense direct
 * solver, or Jacobian-vector products (<v>_jvp) with the matrix-free
 * Krylov solver SPGMR.  Prints a CSV: t, then the states.
 *
 * Build (SUNDIALS 6; see Makefile):  make MODEL_DIR=../../generated/gyrostat
 * Usage:  build/cvode_<variant> [jac=dense|krylov] [t_end=10] [dt=0.5]
 *                               [rtol=1e-10] [atol=1e-12] [NAME=VALUE ...]
 *   NAME   a parameter (applied before the operating point is computed), a
 *          state (absolute initial value) or an input (constant value).
 * The start is the model's operating point for the parameters
 * (<v>_operating_point), then the NAME=VALUE states.  Exit status 0 on
 * success, 1 if CVODE or the model fails, 2 on bad arguments.
 *
 * The model is chosen at compile time: -DVARIANT=gyrostat
 * -DVARIANT_UPPER=GYROSTAT -DVARIANT_HEADER='"gyrostat.h"'.
 * Licence: MIT (see the repository's README).
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cvode/cvode.h>
#include <nvector/nvector_serial.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunlinsol/sunlinsol_spgmr.h>
#include <sunmatrix/sunmatrix_dense.h>

#include VARIANT_HEADER

#define CAT_(a, b) a##b
#define CAT(a, b) CAT_(a, b)
#define F(name) CAT(VARIANT, CAT(_, name))   /* gyrostat_rhs_w, ... */
#define M(name) CAT(VARIANT_UPPER, CAT(_, name))   /* GYROSTAT_NX, ... */
#define NX M(NX)
#define NUA (M(NU) > 0 ? M(NU) : 1)
#define NPA (M(NP) > 0 ? M(NP) : 1)

/* Everything the callbacks need: parameters, inputs and one work array. */
typedef struct {
  double p[NPA];
  double u[NUA];
  double work[M(WORK_SIZE)];
  double A[NX * NX];      /* dense Jacobian (compressed-column variants) */
  int status;             /* the last nonzero flexgen status */
} model_data;

/* x' = f(t, x): CVODE's right-hand side; a flexgen failure is unrecoverable */
static int rhs(sunrealtype t, N_Vector x, N_Vector xdot, void *user)
{
  model_data *d = (model_data *)user;
  int st = F(rhs_w)(t, N_VGetArrayPointer(x), d->u, d->p, N_VGetArrayPointer(xdot), d->work);
  if (st != FLEXGEN_OK) d->status = st;
  return st == FLEXGEN_OK ? 0 : -1;
}

/* J = df/dx, dense column-major like SUNDenseMatrix */
static int jac(sunrealtype t, N_Vector x, N_Vector fx, SUNMatrix J, void *user, N_Vector t1,
               N_Vector t2, N_Vector t3)
{
  model_data *d = (model_data *)user;
  double *out = SUNDenseMatrix_Data(J);
  int st;
  (void)fx;
  (void)t1;
  (void)t2;
  (void)t3;
#if M(JAC_SPARSE)
  st = F(linearize_w)(t, N_VGetArrayPointer(x), d->u, d->p, d->A, 0, d->work);
  if (st == FLEXGEN_OK) memcpy(out, d->A, sizeof(double) * NX * NX);
#else
  st = F(jac_w)(t, N_VGetArrayPointer(x), d->u, d->p, out, 0, 0, d->work);
#endif
  if (st != FLEXGEN_OK) d->status = st;
  return st == FLEXGEN_OK ? 0 : -1;
}

/* Jv = (df/dx) v by one jvp (about three rhs evaluations) */
static int jtimes(N_Vector v, N_Vector Jv, sunrealtype t, N_Vector x, N_Vector fx, void *user,
                  N_Vector tmp)
{
  model_data *d = (model_data *)user;
  int st = F(jvp_w)(t, N_VGetArrayPointer(x), d->u, d->p, N_VGetArrayPointer(v), 0, 0, 0,
                    N_VGetArrayPointer(Jv), d->work);
  (void)fx;
  (void)tmp;
  if (st != FLEXGEN_OK) d->status = st;
  return st == FLEXGEN_OK ? 0 : -1;
}

/* index of name[0..len-1] in names[0..n-1], or -1 */
static int lookup(const char *const *names, int n, const char *name, size_t len)
{
  int k;
  for (k = 0; k < n; ++k)
    if (strlen(names[k]) == len && strncmp(names[k], name, len) == 0) return k;
  return -1;
}

typedef struct {
  int krylov;
  double t_end, dt, rtol, atol;
} options;

/* pass 0: options and parameters; pass 1: states and inputs.  0 or 2. */
static int parse(int argc, char **argv, int pass, options *o, model_data *d, double *x)
{
  int a, k;
  for (a = 1; a < argc; ++a) {
    const char *eq = strchr(argv[a], '=');
    size_t len;
    char *end;
    double val;
    if (eq == 0) {
      fprintf(stderr, "cvode_flexgen: argument %s is not NAME=VALUE\n", argv[a]);
      return 2;
    }
    len = (size_t)(eq - argv[a]);
    if (len == 3 && strncmp(argv[a], "jac", 3) == 0) {
      if (strcmp(eq + 1, "dense") != 0 && strcmp(eq + 1, "krylov") != 0) {
        fprintf(stderr, "cvode_flexgen: jac must be dense or krylov\n");
        return 2;
      }
      o->krylov = strcmp(eq + 1, "krylov") == 0;
      continue;
    }
    val = strtod(eq + 1, &end);
    if (end == eq + 1 || *end != '\0') {
      fprintf(stderr, "cvode_flexgen: %s needs a number\n", argv[a]);
      return 2;
    }
    if (pass == 0) {
      if (len == 5 && strncmp(argv[a], "t_end", 5) == 0) o->t_end = val;
      else if (len == 2 && strncmp(argv[a], "dt", 2) == 0) o->dt = val;
      else if (len == 4 && strncmp(argv[a], "rtol", 4) == 0) o->rtol = val;
      else if (len == 4 && strncmp(argv[a], "atol", 4) == 0) o->atol = val;
      else if ((k = lookup(F(param_names), M(NP), argv[a], len)) >= 0) d->p[k] = val;
      else if (lookup(F(state_names), NX, argv[a], len) < 0
               && lookup(F(input_names), M(NU), argv[a], len) < 0) {
        fprintf(stderr, "cvode_flexgen: unknown name in %s\n", argv[a]);
        return 2;
      }
    } else if ((k = lookup(F(state_names), NX, argv[a], len)) >= 0) {
      x[k] = val;
    } else if ((k = lookup(F(input_names), M(NU), argv[a], len)) >= 0) {
      d->u[k] = val;
    }
  }
  return 0;
}

/* CVODE with the dense Jacobian or SPGMR with jtimes; returns the exit status */
static int integrate(const options *o, model_data *d, double *x0)
{
  SUNContext ctx;
  N_Vector x;
  SUNMatrix A = 0;
  SUNLinearSolver LS;
  void *mem;
  sunrealtype t = 0.0;
  long n, k;
  int j, rc = 0;
  if (SUNContext_Create(0, &ctx) != 0) return 1;
  x = N_VNew_Serial(NX, ctx);
  memcpy(N_VGetArrayPointer(x), x0, sizeof(double) * NX);
  mem = CVodeCreate(CV_BDF, ctx);
  if (CVodeInit(mem, rhs, 0.0, x) != CV_SUCCESS || CVodeSetUserData(mem, d) != CV_SUCCESS
      || CVodeSStolerances(mem, o->rtol, o->atol) != CV_SUCCESS
      || CVodeSetMaxNumSteps(mem, 1000000) != CV_SUCCESS) return 1;
  if (o->krylov) {
    LS = SUNLinSol_SPGMR(x, SUN_PREC_NONE, 0, ctx);
    if (CVodeSetLinearSolver(mem, LS, 0) != CV_SUCCESS
        || CVodeSetJacTimes(mem, 0, jtimes) != CV_SUCCESS) return 1;
  } else {
    A = SUNDenseMatrix(NX, NX, ctx);
    LS = SUNLinSol_Dense(x, A, ctx);
    if (CVodeSetLinearSolver(mem, LS, A) != CV_SUCCESS || CVodeSetJacFn(mem, jac) != CV_SUCCESS)
      return 1;
  }
  n = (long)(o->t_end / o->dt + 0.5);
  for (k = 0; k <= n; ++k) {
    if (k > 0 && CVode(mem, (double)k * o->dt, x, &t, CV_NORMAL) < 0) {
      fprintf(stderr, "cvode_flexgen: CVODE failed at t = %g (flexgen status %d)\n", t,
              d->status);
      rc = 1;
      break;
    }
    printf("%.17g", (double)k * o->dt);
    for (j = 0; j < NX; ++j) printf(",%.17g", N_VGetArrayPointer(x)[j]);
    printf("\n");
  }
  CVodeFree(&mem);
  SUNLinSolFree(LS);
  if (A) SUNMatDestroy(A);
  N_VDestroy(x);
  SUNContext_Free(&ctx);
  return rc;
}

int main(int argc, char **argv)
{
  static model_data d;
  options o = {0, 10.0, 0.5, 1e-10, 1e-12};
  double x0[NX];
  int j, bad = -1, st;
  memset(&d, 0, sizeof(d));
  if (F(default_params)(d.p) != FLEXGEN_OK) return 2;
  if (parse(argc, argv, 0, &o, &d, x0) != 0) return 2;
  st = F(check_params_w)(d.p, &bad, d.work);
  if (st != FLEXGEN_OK) {
    fprintf(stderr, "cvode_flexgen: invalid parameters (status %d, parameter %s)\n", st,
            bad >= 0 ? F(param_names)[bad] : "-");
    return 2;
  }
  if (F(operating_point_w)(d.p, x0, d.u, d.work) != FLEXGEN_OK) return 2;
  if (parse(argc, argv, 1, &o, &d, x0) != 0) return 2;
  if (!(o.t_end >= 0.0) || !(o.dt > 0.0) || !(o.rtol > 0.0) || !(o.atol > 0.0)) {
    fprintf(stderr, "cvode_flexgen: need t_end >= 0, dt > 0, rtol > 0, atol > 0\n");
    return 2;
  }
  printf("t");
  for (j = 0; j < NX; ++j) printf(",%s", F(state_names)[j]);
  printf("\n");
  return integrate(&o, &d, x0);
}
