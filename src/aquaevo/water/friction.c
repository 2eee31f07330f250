// Skin friction (config key skin_friction = C_f): the tangential stress -1/2 rho C_f |u_t| u_t on
// every face element, u_t = u - (u.n) n the local velocity relative to the water along the face.
//
// |u_t| u_t is not a polynomial in the face coordinates, so it is integrated by quadrature: a
// rectangle (a box face) cut into 2 x 2 quarters, each with the 2 x 2 Gauss-Legendre rule (16
// points), a convex polygon (a mesh triangle, a covered part of a face) by fanning it
// into triangles, each with the 7-point degree-5 rule (Dunavant 1985). A face in translation has a
// constant integrand: exact. The error under rotation is measured in tests/test_water_terms.py and
// stated in docs/explanation/water.md. The NumPy twin uses the same points (water/reference.py).

#include <math.h>

#include <mujoco/mujoco.h>

#include "vec3.h"
#include "water.h"

// the stress at the face point x (geom frame) times weight wt, into F and T (about the origin)
static void aq_friction_point(mjtNum kf, const mjtNum x[3], const mjtNum n[3], mjtNum wt,
                              const mjtNum u[3], const mjtNum w[3], mjtNum F[3], mjtNum T[3]) {
  mjtNum ux[3], ut[3], tau[3], r[3];
  v_cross(ux, w, x);
  v_add(ux, u);
  v_copy(ut, ux);
  v_addscl(ut, n, -v_dot(ux, n));
  v_scl(tau, ut, -kf * wt * v_norm(ut));
  v_cross(r, x, tau);
  v_add(F, tau);
  v_add(T, r);
}

// the 7-point degree-5 rule on a triangle (Dunavant 1985): barycentric points and weights (the
// weights sum to 1: times the triangle's area)
static void aq_dunavant7(mjtNum bary[7][3], mjtNum weight[7]) {
  const mjtNum r15 = sqrt(15.0);
  const mjtNum b1 = (6 - r15) / 21, b2 = (6 + r15) / 21;
  const mjtNum w1 = (155 - r15) / 1200, w2 = (155 + r15) / 1200;
  const mjtNum rule[7][4] = {{1.0 / 3, 1.0 / 3, 1.0 / 3, 9.0 / 40},
                             {1 - 2 * b1, b1, b1, w1}, {b1, 1 - 2 * b1, b1, w1},
                             {b1, b1, 1 - 2 * b1, w1}, {1 - 2 * b2, b2, b2, w2},
                             {b2, 1 - 2 * b2, b2, w2}, {b2, b2, 1 - 2 * b2, w2}};
  for (int q = 0; q < 7; q++) {
    for (int k = 0; k < 3; k++) bary[q][k] = rule[q][k];
    weight[q] = rule[q][3];
  }
}

// The same stress on a face of a box, in the box's own frame: the face's normal is sgn e_ax and
// its axes e_i1 e_i2, (ax, i1, i2) cyclic, the point x = xa e_ax + s e_i1 + t e_i2. Every product
// with a zero component of x, n, e1 or e2 that aq_friction_point forms is left out, and every other
// operation is the same, in the same order: the same numbers to the last bit (the sums it drops
// add exact zeros), in about a third of the work. tests/test_water_terms.py holds it to the NumPy
// twin; the physical study's replays hold it to the general path bit for bit.
static inline void aq_box_friction_point(mjtNum kw, int ax, int i1, int i2, mjtNum xa, mjtNum s,
                                         mjtNum t, const mjtNum u[3], const mjtNum w[3],
                                         mjtNum F[3], mjtNum T[3]) {
  // u_t = u + w x x less its normal part, which cancels exactly
  const mjtNum ut1 = (w[i2] * xa - w[ax] * t) + u[i1];
  const mjtNum ut2 = (w[ax] * s - w[i1] * xa) + u[i2];
  const mjtNum sc = kw * sqrt(ut1 * ut1 + ut2 * ut2);
  const mjtNum tau1 = sc * ut1, tau2 = sc * ut2;
  F[i1] += tau1;
  F[i2] += tau2;
  T[ax] += s * tau2 - t * tau1;
  T[i1] += -(xa * tau2);
  T[i2] += xa * tau1;
}

void aq_box_face_friction(mjtNum kf, const mjtNum size[3], int face, const aqCover* cov,
                          int ncov, const mjtNum u[3], const mjtNum w[3], mjtNum F[3],
                          mjtNum T[3]) {
  const int ax = face / 2, sgn = face % 2 ? 1 : -1, i1 = (ax + 1) % 3, i2 = (ax + 2) % 3;
  const mjtNum a = size[i1], h = size[i2], xa = sgn * size[ax];
  const mjtNum g = 0.5 / sqrt(3.0);
  const mjtNum node[4] = {-0.5 - g, -0.5 + g, 0.5 - g, 0.5 + g};
  const mjtNum kw = -kf * (a * h / 4);
  // the 16 stresses first (independent: the compiler may pair their square roots), then summed
  // in aq_friction_point's order
  mjtNum S[16], Tt[16], t1[16], t2[16];
  for (int i = 0; i < 4; i++) {
    for (int j = 0; j < 4; j++) {
      S[4 * i + j] = a * node[i];
      Tt[4 * i + j] = h * node[j];
    }
  }
  for (int p = 0; p < 16; p++) {
    const mjtNum ut1 = (w[i2] * xa - w[ax] * Tt[p]) + u[i1];
    const mjtNum ut2 = (w[ax] * S[p] - w[i1] * xa) + u[i2];
    const mjtNum sc = kw * sqrt(ut1 * ut1 + ut2 * ut2);
    t1[p] = sc * ut1;
    t2[p] = sc * ut2;
  }
  for (int p = 0; p < 16; p++) {
    F[i1] += t1[p];
    F[i2] += t2[p];
    T[ax] += S[p] * t2[p] - Tt[p] * t1[p];
    T[i1] += -(xa * t2[p]);
    T[i2] += xa * t1[p];
  }
  // less the covered parts (the polygons' 7-point rule, as aq_polygon_friction)
  mjtNum bary[7][3], weight[7];
  aq_dunavant7(bary, weight);
  for (int c = 0; c < ncov; c++) {
    if (cov[c].face != face) continue;
    const mjtNum(*P)[2] = (const mjtNum(*)[2])cov[c].P;
    const mjtNum sign = -cov[c].sign;
    for (int k = 1; k + 1 < cov[c].np; k++) {
      const mjtNum* p0 = P[0];
      const mjtNum* p1 = P[k];
      const mjtNum* p2 = P[k + 1];
      mjtNum area = 0.5 * fabs((p1[0] - p0[0]) * (p2[1] - p0[1]) -
                               (p2[0] - p0[0]) * (p1[1] - p0[1]));
      for (int q = 0; q < 7; q++) {
        mjtNum s = bary[q][0] * p0[0] + bary[q][1] * p1[0] + bary[q][2] * p2[0];
        mjtNum t = bary[q][0] * p0[1] + bary[q][1] * p1[1] + bary[q][2] * p2[1];
        aq_box_friction_point(-kf * (sign * area * weight[q]), ax, i1, i2, xa, s, t, u, w, F, T);
      }
    }
  }
}

void aq_rect_friction(mjtNum kf, const mjtNum c[3], const mjtNum e1[3], const mjtNum e2[3],
                      const mjtNum n[3], mjtNum a, mjtNum h, const mjtNum u[3],
                      const mjtNum w[3], mjtNum F[3], mjtNum T[3]) {
  // the face cut into 2 x 2 quarters, each with the 2 x 2 Gauss-Legendre rule: nodes at
  // +-1/2 +- 1/(2 sqrt 3) of the half sizes, every weight a h / 4
  const mjtNum g = 0.5 / sqrt(3.0);
  const mjtNum node[4] = {-0.5 - g, -0.5 + g, 0.5 - g, 0.5 + g};
  for (int i = 0; i < 4; i++) {
    for (int j = 0; j < 4; j++) {
      mjtNum x[3];
      v_copy(x, c);
      v_addscl(x, e1, a * node[i]);
      v_addscl(x, e2, h * node[j]);
      aq_friction_point(kf, x, n, a * h / 4, u, w, F, T);
    }
  }
}

void aq_polygon_friction(mjtNum kf, const mjtNum c[3], const mjtNum e1[3], const mjtNum e2[3],
                         const mjtNum n[3], const mjtNum P[][2], int np, mjtNum sign,
                         const mjtNum u[3], const mjtNum w[3], mjtNum F[3], mjtNum T[3]) {
  mjtNum bary[7][3], weight[7];
  aq_dunavant7(bary, weight);
  for (int k = 1; k + 1 < np; k++) {
    const mjtNum* p0 = P[0];
    const mjtNum* p1 = P[k];
    const mjtNum* p2 = P[k + 1];
    mjtNum area = 0.5 * fabs((p1[0] - p0[0]) * (p2[1] - p0[1]) - (p2[0] - p0[0]) * (p1[1] - p0[1]));
    for (int q = 0; q < 7; q++) {
      mjtNum s = bary[q][0] * p0[0] + bary[q][1] * p1[0] + bary[q][2] * p2[0];
      mjtNum t = bary[q][0] * p0[1] + bary[q][1] * p1[1] + bary[q][2] * p2[1];
      mjtNum x[3];
      v_copy(x, c);
      v_addscl(x, e1, s);
      v_addscl(x, e2, t);
      aq_friction_point(kf, x, n, sign * area * weight[q], u, w, F, T);
    }
  }
}
