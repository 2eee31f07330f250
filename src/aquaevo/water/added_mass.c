// Added mass (config key added_mass = true): the inertia of the water a body carries with it.
//
// Each geom's added mass and added inertia are those of an ellipsoid in ideal (potential) flow,
// Lamb (1932, art. 373): along its semi-axis a, m_x = rho V alpha0 / (2 - alpha0), and about it
// I_x = rho V / 5 (b^2 - c^2)^2 (gamma0 - beta0) / (2 (b^2 - c^2) + (b^2 + c^2) (beta0 - gamma0)),
// V = 4/3 pi a b c, alpha0 = 2/3 a b c R_D(b^2, c^2, a^2) and cyclically (Carlson's symmetric
// elliptic integral; alpha0 + beta0 + gamma0 = 2). A sphere is its own ellipsoid (1/2 rho V, no
// added inertia); a box (a mesh: its equivalent-inertia box, MuJoCo's geom size) is the ellipsoid
// whose principal sections have the box's areas: semi-axes 2 / sqrt(pi) times the half sizes.
// A body's added mass is the sum of its geoms' (no interaction between geoms), about its centre
// of mass, as a 6 x 6 matrix A in the world frame (linear, angular).
//
// The water is a Kirchhoff fluid: on a body with velocity nu = (v, w) relative to the water at its
// centre of mass, impulse (P, L) = A nu, the force and torque are
//   F = -[A_11 (a - w x v) + A_12 alpha + w x P],  T = -[A_21 (a - w x v) + A_22 alpha + w x L + v x P]
// (a, alpha: the point's linear and the angular acceleration, world frame). The terms in the
// acceleration are J^T A J qacc with J the body's Jacobian: they are added to MuJoCo's mass
// matrix (d->M) in the passive stage, which is then factorised again, so that qacc, the
// constraint solver (Newton, CG) and every RK4 stage see them; the rest (with the velocity
// product J_dot qvel of the accelerations) is a passive force. A passive stage that finds d->M as
// it left it (no new position stage) does not add the matrix again.

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include <mujoco/mujoco.h>

#include "vec3.h"
#include "water.h"

// Carlson's R_D(x, y, z), x, y >= 0 (not both 0), z > 0, by its duplication theorem
static mjtNum aq_carlson_rd(mjtNum x, mjtNum y, mjtNum z) {
  mjtNum sum = 0, scale = 1;
  for (int i = 0; i < 200; i++) {
    mjtNum sx = sqrt(x), sy = sqrt(y), sz = sqrt(z);
    mjtNum lam = sx * sy + sx * sz + sy * sz;
    sum += scale / (sz * (z + lam));
    scale *= 0.25;
    x = 0.25 * (x + lam);
    y = 0.25 * (y + lam);
    z = 0.25 * (z + lam);
    mjtNum mean = (x + y + 3 * z) / 5;
    mjtNum dev = fmax(fabs(mean - x), fmax(fabs(mean - y), fabs(mean - z))) / mean;
    if (dev < 1e-15) break;
  }
  mjtNum mean = (x + y + 3 * z) / 5;
  return 3 * sum + scale / (mean * sqrt(mean));
}

// the rotational added inertia about the axis whose other semi-axes are b, c
static mjtNum aq_lamb_inertia(mjtNum vol, mjtNum b, mjtNum c, mjtNum beta, mjtNum gamma) {
  mjtNum d = b * b - c * c;
  if (fabs(d) <= 1e-12 * (b * b + c * c)) return 0;  // symmetric about it: none
  return vol / 5 * d * d * (gamma - beta) / (2 * d + (b * b + c * c) * (beta - gamma));
}

void aq_added_mass_geom(const mjModel* m, aqGeom* g, mjtNum density) {
  const mjtNum* s = m->geom_size + 3 * g->geom;
  mjtNum e[3];
  if (g->type == mjGEOM_SPHERE) {
    e[0] = e[1] = e[2] = s[0];
  } else {
    for (int i = 0; i < 3; i++) e[i] = 2 / sqrt(mjPI) * s[i];
  }
  mjtNum abc = e[0] * e[1] * e[2], vol = density * 4.0 / 3.0 * mjPI * abc;
  mjtNum k[3];
  for (int i = 0; i < 3; i++) {
    const mjtNum a = e[i], b = e[(i + 1) % 3], c = e[(i + 2) % 3];
    k[i] = 2.0 / 3.0 * abc * aq_carlson_rd(b * b, c * c, a * a);
  }
  for (int i = 0; i < 3; i++) {
    const int i1 = (i + 1) % 3, i2 = (i + 2) % 3;
    g->am[i] = vol * k[i] / (2 - k[i]);
    g->ai[i] = aq_lamb_inertia(vol, e[i1], e[i2], k[i1], k[i2]);
  }
}

// A (6 x 6, row-major, linear then angular) of body b about its centre of mass, world frame
static void aq_body_added_mass(const mjModel* m, const mjData* d, const aqWater* W, int first,
                               int last, mjtNum A[36]) {
  memset(A, 0, 36 * sizeof(mjtNum));
  const mjtNum* p = d->xipos + 3 * W->geom[first].body;
  for (int i = first; i < last; i++) {
    const aqGeom* g = W->geom + i;
    const mjtNum* R = d->geom_xmat + 9 * g->geom;
    mjtNum Mw[9] = {0}, Iw[9] = {0}, r[3], X[9];  // R diag R^T; [r]x, r from p to the centre
    for (int a = 0; a < 3; a++) {
      for (int b = 0; b < 3; b++) {
        for (int k = 0; k < 3; k++) {
          Mw[3 * a + b] += R[3 * a + k] * g->am[k] * R[3 * b + k];
          Iw[3 * a + b] += R[3 * a + k] * g->ai[k] * R[3 * b + k];
        }
      }
    }
    v_sub(r, d->geom_xpos + 3 * g->geom, p);
    mjtNum Xr[9] = {0, -r[2], r[1], r[2], 0, -r[0], -r[1], r[0], 0};
    memcpy(X, Xr, sizeof(X));
    // A_11 += Mw, A_12 += -Mw X, A_21 += X Mw, A_22 += Iw - X Mw X
    mjtNum MX[9], XM[9], XMX[9];
    mju_mulMatMat(MX, Mw, X, 3, 3, 3);
    mju_mulMatMat(XM, X, Mw, 3, 3, 3);
    mju_mulMatMat(XMX, XM, X, 3, 3, 3);
    for (int a = 0; a < 3; a++) {
      for (int b = 0; b < 3; b++) {
        A[6 * a + b] += Mw[3 * a + b];
        A[6 * a + 3 + b] -= MX[3 * a + b];
        A[6 * (3 + a) + b] += XM[3 * a + b];
        A[6 * (3 + a) + 3 + b] += Iw[3 * a + b] - XMX[3 * a + b];
      }
    }
  }
}

void aq_added_mass_refuse_model(const mjModel* m) {
  if (m->opt.solver == mjSOL_PGS) {
    mju_error("aquaevo.water: added_mass needs MuJoCo's Newton or CG solver (the PGS solver "
              "builds its constraint projection before the passive stage and would not see the "
              "added mass); set <option solver=\"Newton\"/>");
  }
  if (m->opt.noslip_iterations > 0) {
    mju_error("aquaevo.water: added_mass cannot be used with the no-slip solver "
              "(noslip_iterations > 0): its constraint projection is built before the passive "
              "stage and would not see the added mass; set noslip_iterations to 0");
  }
  if (m->opt.enableflags & mjENBL_SLEEP) {
    mju_error("aquaevo.water: added_mass cannot be used with sleeping trees (enableflags "
              "sleep): MuJoCo clears only the awake rows of the mass matrix; disable sleep");
  }
}

void aq_added_mass_refuse_simple(const mjModel* m, int b) {
  for (int j = 0; j < m->body_dofnum[b]; j++) {
    if (m->dof_simplenum[m->body_dofadr[b] + j]) {
      const char* name = mj_id2name(m, mjOBJ_BODY, b);
      mju_error("aquaevo.water: body '%s' (id %d) is 'simple' to MuJoCo (its mass matrix is "
                "kept diagonal), which cannot hold its added mass; mark it <body "
                "simple=\"false\"> (MjsBody.simple = 0; aquaevo's add_water does it)",
                name ? name : "(unnamed)", b);
    }
  }
}

// sum += J^T A J for body b, J (6 x nv) its Jacobian, over the dofs of its chain only: the other
// columns of J are zero, so this is mju_mulMatMat then mju_mulMatTMat term for term, in their
// order, less the exact zeros (the same numbers to the last bit, a fraction of the work for a body
// low in a tree). AJ: 6 x nv and Ma: nv x nv of work space.
static void aq_add_JtAJ(int nv, const mjModel* m, int b, const mjtNum A[36], const mjtNum* J,
                        mjtNum* AJ, mjtNum* Ma, mjtNum* sum) {
  int ch[64], n = 0;
  while (b > 0 && m->body_dofnum[b] == 0) b = m->body_parentid[b];
  for (int v = b > 0 ? m->body_dofadr[b] + m->body_dofnum[b] - 1 : -1; v >= 0;
       v = m->dof_parentid[v]) {
    if (n == 64) {  // a longer chain: the dense products
      mju_mulMatMat(AJ, A, J, 6, 6, nv);
      mju_mulMatTMat(Ma, J, AJ, 6, nv, nv);
      for (int k = 0; k < nv * nv; k++) sum[k] += Ma[k];
      return;
    }
    ch[n++] = v;
  }
  // AJ (6 x n): row r is sum over c, in order, of J's row c times A[r][c] where A[r][c] != 0
  for (int r = 0; r < 6; r++) {
    mjtNum* row = AJ + r * n;
    for (int k = 0; k < n; k++) row[k] = 0;
    for (int c = 0; c < 6; c++) {
      mjtNum a = A[6 * r + c];
      if (!a) continue;
      for (int k = 0; k < n; k++) row[k] += J[c * nv + ch[k]] * a;
    }
  }
  // Ma (n x n) = J^T AJ: row j is sum over i, in order, of AJ's row i times J[i][j] where != 0
  for (int k = 0; k < n * n; k++) Ma[k] = 0;
  for (int i = 0; i < 6; i++) {
    for (int j = 0; j < n; j++) {
      mjtNum t = J[i * nv + ch[j]];
      if (!t) continue;
      for (int k = 0; k < n; k++) Ma[j * n + k] += AJ[i * n + k] * t;
    }
  }
  for (int j = 0; j < n; j++) {
    for (int k = 0; k < n; k++) sum[ch[j] * nv + ch[k]] += Ma[j * n + k];
  }
}

void aq_added_mass(const mjModel* m, mjData* d, aqWater* W) {
  const int nv = m->nv;
  if (!nv || !W->ngeom) return;
  aq_added_mass_refuse_model(m);
  mjtNum* J = W->scratch;     // 6 x nv: jacp over jacr
  mjtNum* Jdot = J + 6 * nv;  // 6 x nv
  mjtNum* AJ = Jdot + 6 * nv; // 6 x nv
  mjtNum* Ma = AJ + 6 * nv;   // nv x nv: one body's J^T A J
  mjtNum* sum = Ma + nv * nv; // nv x nv: every body's
  // a passive stage after a fresh position stage adds the matrix; one that finds d->M as it left
  // it (mj_forwardSkip past the position stage) does not add it twice
  mjtNum* qf = sum + nv * nv; // nv
  // mj_applyFT takes its dense path (mj_jac) below MuJoCo's sparse threshold
  int dense = m->opt.jacobian == mjJAC_DENSE || (m->opt.jacobian == mjJAC_AUTO && nv < 60);
  int fresh = !W->M_after_valid || memcmp(d->M, W->M_after, m->nC * sizeof(mjtNum));
  if (fresh) memset(sum, 0, nv * nv * sizeof(mjtNum));
  int i = 0;
  while (i < W->ngeom) {
    int first = i, b = W->geom[i].body;
    while (i < W->ngeom && W->geom[i].body == b) i++;
    mjtNum A[36];
    aq_body_added_mass(m, d, W, first, i, A);
    const mjtNum* p = d->xipos + 3 * b;
    mj_jac(m, d, J, J + 3 * nv, p, b);
    mj_jacDot(m, d, Jdot, Jdot + 3 * nv, p, b);
    // the body's velocity relative to the water, and its accelerations at qacc = 0
    mjtNum nu[6] = {0}, acc0[6] = {0};
    for (int r = 0; r < 6; r++) {
      for (int k = 0; k < nv; k++) {
        nu[r] += J[r * nv + k] * d->qvel[k];
        acc0[r] += Jdot[r * nv + k] * d->qvel[k];
      }
    }
    for (int r = 0; r < 3; r++) nu[r] -= m->opt.wind[r];
    mjtNum wxv[3], imp[6] = {0}, q[6], F[6] = {0};
    v_cross(wxv, nu + 3, nu);
    for (int r = 0; r < 3; r++) {
      q[r] = acc0[r] - wxv[r];
      q[3 + r] = acc0[3 + r];
    }
    for (int r = 0; r < 6; r++) {
      for (int c = 0; c < 6; c++) {
        imp[r] += A[6 * r + c] * nu[c];
        F[r] -= A[6 * r + c] * q[c];
      }
    }
    mjtNum wxP[3], wxL[3], vxP[3];
    v_cross(wxP, nu + 3, imp);
    v_cross(wxL, nu + 3, imp + 3);
    v_cross(vxP, nu, imp);
    for (int r = 0; r < 3; r++) {
      F[r] -= wxP[r];
      F[3 + r] -= wxL[r] + vxP[r];
    }
    if (dense) {  // mj_applyFT's dense path on the Jacobian already at hand
      mju_mulMatTVec(qf, J, F, 3, nv);
      mju_addTo(d->qfrc_passive, qf, nv);
      mju_mulMatTVec(qf, J + 3 * nv, F + 3, 3, nv);
      mju_addTo(d->qfrc_passive, qf, nv);
    } else {
      mj_applyFT(m, d, F, F + 3, p, b, d->qfrc_passive);
    }
    if (fresh) aq_add_JtAJ(nv, m, b, A, J, AJ, Ma, sum);
  }
  if (fresh) {
    for (int r = 0; r < nv; r++) {
      for (int k = m->M_rowadr[r]; k < m->M_rowadr[r] + m->M_rownnz[r]; k++) {
        d->M[k] += sum[r * nv + m->M_colind[k]];
      }
    }
    mj_factorM(m, d);
    memcpy(W->M_after, d->M, m->nC * sizeof(mjtNum));
    W->M_after_valid = 1;
  }
}
