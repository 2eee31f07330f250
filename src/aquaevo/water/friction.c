// Skin friction (config key skin_friction = C_f): the tangential stress -1/2 rho C_f |u_t| u_t on
// every face element, u_t = u - (u.n) n the local velocity relative to the water along the face.
//
// |u_t| u_t is not a polynomial in the face coordinates, so it is integrated by quadrature: a
// rectangle (a box face) cut into 2 x 2 quarters, each with the 2 x 2 Gauss-Legendre rule (16
// points), a convex polygon (a mesh triangle, a covered part of a face) by fanning it
// into triangles, each with the 7-point degree-5 rule (Dunavant 1985). A face in translation has a
// constant integrand: exact. The error under rotation is measured in tests/test_water_terms.py and
// stated in docs/water.md. The NumPy twin uses the same points (water/reference.py).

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
  const mjtNum r15 = sqrt(15.0);
  const mjtNum b1 = (6 - r15) / 21, b2 = (6 + r15) / 21;
  const mjtNum bary[7][3] = {{1.0 / 3, 1.0 / 3, 1.0 / 3},
                             {1 - 2 * b1, b1, b1}, {b1, 1 - 2 * b1, b1}, {b1, b1, 1 - 2 * b1},
                             {1 - 2 * b2, b2, b2}, {b2, 1 - 2 * b2, b2}, {b2, b2, 1 - 2 * b2}};
  const mjtNum w1 = (155 - r15) / 1200, w2 = (155 + r15) / 1200;
  const mjtNum weight[7] = {9.0 / 40, w1, w1, w1, w2, w2, w2};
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
