// Shedding (config key shedding = true): the momentum a body's trailing edges shed into its wake,
// the reactive thrust of elongated-body theory (Lighthill 1960, 1971) and the lift of a slender
// wing (Jones 1946), made finite-span by Helmbold's (1942) rule.
//
// Each face of a box (its outward normal e along the box's axis a) is a trailing edge where the
// flow leaves the box through it. V is the face centre's velocity relative to the water, u = -V . e
// the speed at which the flow leaves over the edge, w_j = V . n_j its speed across the box along
// each of the two other axes. The section behind the face carries the water's lateral momentum
// m_j w_j n_j per length, m_j = k_j pi/4 rho (b_j^2 - c_j^2): a flat plate's added mass per length
// (Lamb 1932 art. 71) of the face's span b_j across n_j, less the spans c_j that other boxes of the
// same tree cover at rest (the covers of occlusion.c, found whatever the key occlusion says: the
// section that goes on past the face; c_j^2 summed over the covered parts' union), times
// Helmbold's k = 2 / (1 + sqrt(1 + (AR/2)^2)), AR = b_j / (the box's length along a), which takes
// slender-body theory (k = 1, AR -> 0) to a wing's 2 pi lift slope (AR -> infinity). The edge
// sheds that momentum at the rate u, and the force on the box at the face centre is Lighthill's
// tail force, gated by the flow's angle at the edge:
//   F = s sum_j m_j w_j (w_j/2 tau - u n_j),  tau = -e,  s = (1 - |w|^2/u^2)^2 where |w| < u, else 0.
// Its power is -s u sum_j m_j w_j^2 / 2 <= 0 (the wake takes energy, never gives it). s -> 1 in the
// small-angle limit, where F is elongated-body theory's; the flow leaving at 45 degrees or more is
// no attached flow, and sheds nothing here (s and its slope reach 0 there together, so that the
// force is smooth in the state, as RK4 needs): without that, a body moving sideways (large w) while
// drifting through an edge (small u) would feel a thrust along the drift growing with it (1/2 m |w|
// u), a negative damping that no separated flow gives. For a thin plate only its normal's m counts
// (the other span is its thickness). The periodic part of the water's lateral momentum (-d/dt of the
// fluid impulse) is the added mass's (added_mass.c); the two together are the large-amplitude
// elongated-body theory of a chain of plates, as in Porez, Boyer & Ijspeert (2014).

#include <math.h>

#include <mujoco/mujoco.h>

#include "vec3.h"
#include "water.h"

// the covered span of face f of g along its coordinate k: the squared lengths of the union of the
// covers' extents (sorted and merged; each cover is convex), summed
static mjtNum aq_covered_span2(const aqWater* W, const aqGeom* g, int f, int k) {
  mjtNum lo[64], hi[64];
  int n = 0;
  for (int c = 0; c < g->cover_num && n < 64; c++) {
    const aqCover* cov = W->cover + g->cover_adr + c;
    if (cov->face != f || cov->sign < 0) continue;
    mjtNum a = cov->P[0][k], b = a;
    for (int v = 1; v < cov->np; v++) {
      a = fmin(a, cov->P[v][k]);
      b = fmax(b, cov->P[v][k]);
    }
    int j = n++;  // insertion by lower end
    while (j > 0 && lo[j - 1] > a) {
      lo[j] = lo[j - 1];
      hi[j] = hi[j - 1];
      j--;
    }
    lo[j] = a;
    hi[j] = b;
  }
  mjtNum sum = 0;
  for (int i = 0; i < n;) {
    mjtNum a = lo[i], b = hi[i];
    for (i++; i < n && lo[i] <= b; i++) b = fmax(b, hi[i]);
    sum += (b - a) * (b - a);
  }
  return sum;
}

void aq_shedding_setup(const mjModel* m, aqWater* W) {
  for (int i = 0; i < W->ngeom; i++) {
    aqGeom* g = W->geom + i;
    for (int f = 0; f < 6; f++) g->shed_m[f][0] = g->shed_m[f][1] = 0;
    if (g->type != mjGEOM_BOX) continue;
    const mjtNum* size = m->geom_size + 3 * g->geom;
    for (int f = 0; f < 6; f++) {
      const int ax = f / 2;
      const mjtNum chord = 2 * size[ax];
      for (int j = 0; j < 2; j++) {
        // motion along axis (ax + 1 + j) % 3; its section's span along the other one, the
        // face's coordinate 1 - j
        const int o = (ax + 2 - j) % 3;
        const mjtNum span = 2 * size[o];
        const mjtNum open = span * span - aq_covered_span2(W, g, f, 1 - j);
        const mjtNum ar = span / chord;
        const mjtNum k = 2 / (1 + sqrt(1 + 0.25 * ar * ar));  // Helmbold's finite span
        g->shed_m[f][j] = open > 0 ? mjPI / 4 * W->cfg.density * k * open : 0;
      }
    }
  }
}

void aq_shedding(const mjModel* m, const aqGeom* g, const mjtNum ul[3], const mjtNum wl[3],
                 mjtNum Fl[3], mjtNum Tl[3]) {
  const mjtNum* size = m->geom_size + 3 * g->geom;
  for (int f = 0; f < 6; f++) {
    const mjtNum m1 = g->shed_m[f][0], m2 = g->shed_m[f][1];
    if (m1 == 0 && m2 == 0) continue;
    const int ax = f / 2, j1 = (ax + 1) % 3, j2 = (ax + 2) % 3;
    const mjtNum sgn = f % 2 ? 1 : -1;
    mjtNum c[3] = {0, 0, 0}, V[3];
    c[ax] = sgn * size[ax];
    v_cross(V, wl, c);
    v_add(V, ul);
    const mjtNum u = -sgn * V[ax], w1 = V[j1], w2 = V[j2];
    const mjtNum cross = w1 * w1 + w2 * w2;
    if (u <= 0 || cross >= u * u) continue;  // not trailing, or beyond 45 degrees: none
    const mjtNum s = (1 - cross / (u * u)) * (1 - cross / (u * u));
    mjtNum F[3] = {0, 0, 0}, T[3];
    F[ax] = -sgn * 0.5 * s * (m1 * w1 * w1 + m2 * w2 * w2);
    F[j1] = -s * m1 * w1 * u;
    F[j2] = -s * m2 * w2 * u;
    v_cross(T, c, F);
    v_add(Fl, F);
    v_add(Tl, T);
  }
}
