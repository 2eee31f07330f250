// Moments of convex polygons and their clipping by a linear function: shared by the water's
// translation units (inlined into each).
#ifndef AQUAEVO_WATER_POLYGON_H_
#define AQUAEVO_WATER_POLYGON_H_

#include <mujoco/mujoco.h>

//---------------------------------- polygon moments -----------------------------------------------

// moments of a polygon (q vertices, either winding) into M (order 00 10 01 20 11 02 30 21 12 03):
// the sum over its edges of the moments of the triangle (origin, P_i, P_i+1), from the exact
// integrals of barycentric monomials, int l1^a l2^b dA = 2 A a! b! / (a + b + 2)!
static inline void aq_polygon_moments(const mjtNum P[][2], int q, mjtNum M[10]) {
  mjtNum S[10] = {0};
  for (int i = 0; i < q; i++) {
    mjtNum x0 = P[i][0], y0 = P[i][1];
    mjtNum x1 = P[(i + 1) % q][0], y1 = P[(i + 1) % q][1];
    mjtNum A = 0.5 * (x0 * y1 - x1 * y0);  // signed area of (origin, P_i, P_i+1)
    mjtNum xx = x0 * x0 + x0 * x1 + x1 * x1, yy = y0 * y0 + y0 * y1 + y1 * y1;
    S[0] += A;
    S[1] += A * (x0 + x1) / 3;
    S[2] += A * (y0 + y1) / 3;
    S[3] += A * xx / 6;
    S[4] += A * (2 * x0 * y0 + 2 * x1 * y1 + x0 * y1 + x1 * y0) / 12;
    S[5] += A * yy / 6;
    S[6] += A * (x0 + x1) * (x0 * x0 + x1 * x1) / 10;
    S[7] += A * (x0 * x0 * (3 * y0 + y1) + 2 * x0 * x1 * (y0 + y1) + x1 * x1 * (y0 + 3 * y1)) / 30;
    S[8] += A * (y0 * y0 * (3 * x0 + x1) + 2 * y0 * y1 * (x0 + x1) + y1 * y1 * (x0 + 3 * x1)) / 30;
    S[9] += A * (y0 + y1) * (y0 * y0 + y1 * y1) / 10;
  }
  mjtNum sign = S[0] < 0 ? -1 : 1;
  for (int j = 0; j < 10; j++) M[j] = sign * S[j];
}

// the part of convex polygon P (n vertices) where f = al + b1 s + b2 t >= 0, into Q (room for
// n + 1: a convex polygon clipped by a line gains at most one vertex)
static inline int aq_clip(const mjtNum P[][2], int n, mjtNum al, mjtNum b1, mjtNum b2, mjtNum Q[][2]) {
  int q = 0;
  for (int i = 0; i < n; i++) {
    const mjtNum* p = P[i];
    const mjtNum* r = P[(i + 1) % n];
    mjtNum fp = al + b1 * p[0] + b2 * p[1];
    mjtNum fr = al + b1 * r[0] + b2 * r[1];
    if (fp >= 0) {
      Q[q][0] = p[0];
      Q[q][1] = p[1];
      q++;
    }
    if ((fp > 0 && fr < 0) || (fp < 0 && fr > 0)) {
      mjtNum lam = fp / (fp - fr);
      Q[q][0] = p[0] + lam * (r[0] - p[0]);
      Q[q][1] = p[1] + lam * (r[1] - p[1]);
      q++;
    }
  }
  return q;
}

#endif  // AQUAEVO_WATER_POLYGON_H_
