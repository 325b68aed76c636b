/*
 * contract.c - the calling contract of a generated variant, from its header
 * alone: every function returns a flexgen_status, a NULL required pointer
 * gives FLEXGEN_BAD_ARG (and writes nothing), NULL outputs are skipped, the
 * work needs no initialisation and only double alignment, check_params
 * reports the first bad parameter (index 0 included) and the pivot test of
 * M at the operating point.  Built by tests/codegen/test_contract.py with
 * -fsanitize=address,undefined for each variant:
 *
 *   cc -DVARIANT=gyrostat -DVARIANT_UPPER=GYROSTAT -DVARIANT_HEADER='"gyrostat.h"' ...
 *
 * Prints one line per failed expectation and "contract ok <n>" at the end;
 * exit status 0 iff every expectation held.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include VARIANT_HEADER

#define CAT_(a, b) a##b
#define CAT(a, b) CAT_(a, b)
#define F(name) CAT(VARIANT, CAT(_, name))
#define M(name) CAT(VARIANT_UPPER, CAT(_, name))

#define NX M(NX)
#define NU M(NU)
#define NP M(NP)
#define NZ M(NZ)
#define NUA (NU > 0 ? NU : 1)
#define NPA (NP > 0 ? NP : 1)
#define BIG (NX * (NX + NU + NP) + NX + NZ + 8)

static int failures = 0, checks = 0;

#define EXPECT(cond, what)                                                    \
  do {                                                                        \
    ++checks;                                                                 \
    if (!(cond)) {                                                            \
      ++failures;                                                             \
      printf("FAIL %s (line %d)\n", what, __LINE__);                          \
    }                                                                         \
  } while (0)

static double out1[BIG], out2[BIG], out3[BIG], out4[BIG];

/* fill the output buffers with a sentinel */
static void sentinel(void)
{
  int k;
  for (k = 0; k < BIG; ++k) out1[k] = out2[k] = out3[k] = out4[k] = 12345.0;
}

static int untouched(void)
{
  int k;
  for (k = 0; k < BIG; ++k)
    if (out1[k] != 12345.0 || out2[k] != 12345.0 || out3[k] != 12345.0 || out4[k] != 12345.0)
      return 0;
  return 1;
}

/* every evaluation function at (t, x, u, p) with work w; the statuses in st */
static void evaluate_all(const double *x, const double *u, const double *p, double *w, int *st)
{
  int n = 0;
  st[n++] = F(rhs_w)(0.1, x, u, p, out1, w);
  st[n++] = F(jac_w)(0.1, x, u, p, out1, out2, out3, w);
  st[n++] = F(jvp_w)(0.1, x, u, p, x, u, p, out1, out2, w);
  st[n++] = F(vjp_w)(0.1, x, u, p, x, out1, out2, out3, w);
  st[n++] = F(mass_matrix_w)(0.1, x, p, out1, w);
  st[n++] = F(forcing_w)(0.1, x, u, p, out1, w);
  st[n++] = F(energy_w)(0.1, x, p, out1, w);
  st[n++] = F(momentum_w)(0.1, x, p, out1, w);
  st[n++] = F(outputs_w)(0.1, x, u, p, out1, w);
  st[n++] = F(linearize_w)(0.1, x, u, p, out1, out2, w);
#if NZ > 0
  st[n++] = F(dae_residual_w)(0.1, x, x, out4, u, p, out1, w);
  st[n++] = F(multipliers_w)(0.1, x, u, p, out1, w);
  st[n++] = F(constraints_w)(0.1, x, p, out1, w);
#endif
  st[n] = -1;
}

#define NFUN 14

int main(void)
{
  static double work[M(WORK_SIZE) + 1], work2[M(WORK_SIZE) + 1];
  double *raw, *w8;
  double p[NPA], x[NX], u[NUA], ref[BIG];
  int st[NFUN], st2[NFUN], k, bad = -1, n;

  EXPECT(F(default_params)(p) == FLEXGEN_OK, "default_params OK");
#if NP > 0
  EXPECT(F(default_params)(0) == FLEXGEN_BAD_ARG, "default_params(NULL) is BAD_ARG");
#endif
  bad = 7;
  EXPECT(F(check_params_w)(p, &bad, work) == FLEXGEN_OK && bad == -1, "defaults valid, bad = -1");
  EXPECT(F(check_params_w)(p, 0, work) == FLEXGEN_OK, "bad_index may be NULL");
  EXPECT(F(check_params_w)(p, &bad, 0) == FLEXGEN_BAD_ARG, "check_params work NULL");
#if NP > 0
  bad = 7;
  EXPECT(F(check_params_w)(0, &bad, work) == FLEXGEN_BAD_ARG && bad == -1, "check_params(NULL)");
  /* a bad first parameter is reported as index 0, with a status, not as "OK" */
  {
    double q[NPA];
    memcpy(q, p, sizeof(q));
    q[0] = NAN;
    EXPECT(F(check_params_w)(q, &bad, work) == FLEXGEN_BAD_PARAM && bad == 0, "NaN p[0]");
    q[0] = INFINITY;
    EXPECT(F(check_params_w)(q, &bad, work) == FLEXGEN_BAD_PARAM && bad == 0, "inf p[0]");
    EXPECT(F(operating_point_w)(q, x, u, work) == FLEXGEN_BAD_PARAM, "operating_point BAD_PARAM");
  }
  EXPECT(F(operating_point_w)(0, x, u, work) == FLEXGEN_BAD_ARG, "operating_point(NULL p)");
#endif
  EXPECT(F(operating_point_w)(p, x, u, 0) == FLEXGEN_BAD_ARG, "operating_point work NULL");
  EXPECT(F(operating_point_w)(p, 0, 0, work) == FLEXGEN_OK, "operating_point NULL outputs");
  EXPECT(F(operating_point_w)(p, x, u, work) == FLEXGEN_OK, "operating_point OK");
  EXPECT(F(param_index)(0) == -1, "param_index(NULL) is -1 (a lookup)");
  EXPECT(F(param_index)("no such parameter") == -1, "param_index unknown is -1");
  for (k = 0; k < NX; ++k) x[k] += 0.01 * (k + 1);   /* off the operating point */

  /* every function: OK at a valid point; NULL outputs are skipped */
  evaluate_all(x, u, p, work, st);
  for (n = 0; st[n] >= 0; ++n) EXPECT(st[n] == FLEXGEN_OK, "evaluation OK");
  EXPECT(F(rhs_w)(0.1, x, u, p, 0, work) == FLEXGEN_OK, "rhs NULL xdot");
  EXPECT(F(jac_w)(0.1, x, u, p, 0, 0, 0, work) == FLEXGEN_OK, "jac NULL outputs");
  EXPECT(F(jvp_w)(0.1, x, u, p, 0, 0, 0, 0, out1, work) == FLEXGEN_OK, "jvp NULL seeds");
  for (k = 0; k < NX; ++k) EXPECT(out1[k] == 0.0, "jvp of zero seeds is zero");
  EXPECT(F(vjp_w)(0.1, x, u, p, 0, out1, 0, 0, work) == FLEXGEN_OK, "vjp NULL seed");

  /* NULL required pointers: BAD_ARG, nothing written */
  sentinel();
  EXPECT(F(rhs_w)(0.1, 0, u, p, out1, work) == FLEXGEN_BAD_ARG, "rhs x NULL");
  EXPECT(F(rhs_w)(0.1, x, u, p, out1, 0) == FLEXGEN_BAD_ARG, "rhs work NULL");
  EXPECT(F(jac_w)(0.1, 0, u, p, out1, out2, out3, work) == FLEXGEN_BAD_ARG, "jac x NULL");
  EXPECT(F(jvp_w)(0.1, 0, u, p, 0, 0, 0, out1, out2, work) == FLEXGEN_BAD_ARG, "jvp x NULL");
  EXPECT(F(vjp_w)(0.1, 0, u, p, 0, out1, out2, out3, work) == FLEXGEN_BAD_ARG, "vjp x NULL");
  EXPECT(F(mass_matrix_w)(0.1, 0, p, out1, work) == FLEXGEN_BAD_ARG, "mass_matrix x NULL");
  EXPECT(F(forcing_w)(0.1, 0, u, p, out1, work) == FLEXGEN_BAD_ARG, "forcing x NULL");
  EXPECT(F(energy_w)(0.1, 0, p, out1, work) == FLEXGEN_BAD_ARG, "energy x NULL");
  EXPECT(F(momentum_w)(0.1, 0, p, out1, work) == FLEXGEN_BAD_ARG, "momentum x NULL");
  EXPECT(F(outputs_w)(0.1, 0, u, p, out1, work) == FLEXGEN_BAD_ARG, "outputs x NULL");
  EXPECT(F(linearize_w)(0.1, 0, u, p, out1, out2, work) == FLEXGEN_BAD_ARG, "linearize x NULL");
#if NP > 0
  EXPECT(F(rhs_w)(0.1, x, u, 0, out1, work) == FLEXGEN_BAD_ARG, "rhs p NULL");
  EXPECT(F(mass_matrix_w)(0.1, x, 0, out1, work) == FLEXGEN_BAD_ARG, "mass_matrix p NULL");
  EXPECT(F(energy_w)(0.1, x, 0, out1, work) == FLEXGEN_BAD_ARG, "energy p NULL");
#endif
#if NU > 0
  EXPECT(F(rhs_w)(0.1, x, 0, p, out1, work) == FLEXGEN_BAD_ARG, "rhs u NULL");
  EXPECT(F(jac_w)(0.1, x, 0, p, out1, out2, out3, work) == FLEXGEN_BAD_ARG, "jac u NULL");
  EXPECT(F(outputs_w)(0.1, x, 0, p, out1, work) == FLEXGEN_BAD_ARG, "outputs u NULL");
#endif
#if NZ > 0
  EXPECT(F(dae_residual_w)(0.1, 0, 0, 0, u, p, out1, work) == FLEXGEN_BAD_ARG, "dae x NULL");
  EXPECT(F(multipliers_w)(0.1, 0, u, p, out1, work) == FLEXGEN_BAD_ARG, "multipliers x NULL");
  EXPECT(F(constraints_w)(0.1, 0, p, out1, work) == FLEXGEN_BAD_ARG, "constraints x NULL");
  EXPECT(F(dae_residual_w)(0.1, x, 0, 0, u, p, out1, work) == FLEXGEN_OK, "dae NULL xdot, z");
  sentinel();
#endif
  EXPECT(untouched(), "nothing written on BAD_ARG");

  /* the work needs no initialisation: NaN-filled and zero-filled give the same bits */
  for (k = 0; k < M(WORK_SIZE); ++k) work[k] = NAN;
  EXPECT(F(rhs_w)(0.1, x, u, p, ref, work) == FLEXGEN_OK, "rhs with NaN work");
  for (k = 0; k < M(WORK_SIZE); ++k) work2[k] = 0.0;
  EXPECT(F(rhs_w)(0.1, x, u, p, out1, work2) == FLEXGEN_OK, "rhs with zero work");
  EXPECT(memcmp(ref, out1, sizeof(double) * NX) == 0, "work contents do not matter (rhs)");
  for (k = 0; k < M(WORK_SIZE); ++k) work[k] = NAN;
  evaluate_all(x, u, p, work, st);
  for (n = 0; st[n] >= 0; ++n) EXPECT(st[n] == FLEXGEN_OK, "evaluation with NaN work");
  for (k = 0; k < M(WORK_SIZE); ++k) work[k] = NAN;
  EXPECT(F(check_params_w)(p, &bad, work) == FLEXGEN_OK, "check_params with NaN work");

  /* double alignment suffices: a work that starts 8 bytes into a block */
  raw = (double *)malloc(sizeof(double) * (M(WORK_SIZE) + 2));
  w8 = raw + 1;
  EXPECT(F(rhs_w)(0.1, x, u, p, out1, w8) == FLEXGEN_OK, "rhs with 8-byte aligned work");
  EXPECT(memcmp(ref, out1, sizeof(double) * NX) == 0, "same result with 8-byte aligned work");
  free(raw);

  /* NaN state: NONFINITE from every evaluation, never OK */
  x[0] = NAN;
  evaluate_all(x, u, p, work, st2);
  for (n = 0; st2[n] >= 0; ++n)
    EXPECT(st2[n] == FLEXGEN_NONFINITE, "NaN state gives NONFINITE");
  x[0] = 0.01;

  printf("contract %s %d checks, %d failed\n", failures ? "FAILED" : "ok", checks, failures);
  return failures ? 1 : 0;
}
