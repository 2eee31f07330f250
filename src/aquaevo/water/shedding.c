// Shedding (config key shedding = true): the momentum a body's trailing edges shed into its wake,
// the reactive thrust of elongated-body theory (Lighthill 1960, 1971) and the lift of a slender
// wing (Jones 1946).
//
// Each box is a plate whose normal n is its thinnest axis. Its trailing edges are its four end
// faces across the two other axes, less the parts that other boxes of the same tree cover at rest
// (the covers of occlusion.c, found whatever the key occlusion says: where a segment meets the
// next one the flow does not leave the body). Through the end face with outward normal e the
// relative flow leaves the plate at u = -V . e, V the face centre's velocity relative to the
// water; w = V . n is its speed across the plate. The section there carries the water's lateral
// momentum m w n per length, m = pi/4 rho b^2 for a section of span b across n (a flat plate's
// added mass per length, Lamb 1932 art. 71); a cover of span c takes pi/4 rho c^2 of it away (the
// section that goes on past the face). Where the flow leaves (u > 0) the edge sheds that momentum
// at the rate u, and the force on the plate at the face centre is Lighthill's tail force
//   F = s m w (w/2 tau - u n),  tau = -e (along the plate, into it),  s = min(1, u / |w|):
// its power on the edge is -s m w^2 u / 2 <= 0 (the wake takes energy, never gives it). Where
// the flow leaves the edge at 45 degrees or less (u >= |w|, a swimming tail's whole beat up to
// Strouhal numbers of about 0.3) s = 1 and F is Lighthill's; beyond, where slender-body theory's
// attached flow fails, s fades it to 0 as the edge stops trailing (u -> 0), so that the force is
// continuous in the state (RK4 needs it). The
// periodic part of the water's lateral momentum (-d/dt of the fluid impulse) is the added mass's
// (added_mass.c); the two together are the large-amplitude elongated-body theory of a chain of
// plates, as in Porez, Boyer & Ijspeert (2014).

#include <math.h>

#include <mujoco/mujoco.h>

#include "vec3.h"
#include "water.h"

void aq_shedding_setup(const mjModel* m, aqWater* W) {
  for (int i = 0; i < W->ngeom; i++) {
    aqGeom* g = W->geom + i;
    for (int f = 0; f < 6; f++) g->shed_m[f] = 0;
    if (g->type != mjGEOM_BOX) continue;
    const mjtNum* size = m->geom_size + 3 * g->geom;
    int t = 0;
    for (int a = 1; a < 3; a++) if (size[a] < size[t]) t = a;
    g->thin = t;
    for (int f = 0; f < 6; f++) {
      int ax = f / 2;
      if (ax == t) continue;
      int b = 3 - ax - t, k = b == (ax + 1) % 3 ? 0 : 1;  // b: face coordinate k
      mjtNum lo = 0, hi = 0;
      int covered = 0;
      for (int c = 0; c < g->cover_num; c++) {
        const aqCover* cov = W->cover + g->cover_adr + c;
        if (cov->face != f || cov->sign < 0) continue;
        for (int v = 0; v < cov->np; v++) {
          mjtNum x = cov->P[v][k];
          if (!covered || x < lo) lo = x;
          if (!covered || x > hi) hi = x;
          covered = 1;
        }
      }
      mjtNum span = 2 * size[b], gone = hi - lo;
      g->shed_m[f] = span > gone ? mjPI / 4 * W->cfg.density * (span * span - gone * gone) : 0;
    }
  }
}

void aq_shedding(const mjModel* m, const aqGeom* g, const mjtNum ul[3], const mjtNum wl[3],
                 mjtNum Fl[3], mjtNum Tl[3]) {
  const mjtNum* size = m->geom_size + 3 * g->geom;
  const int t = g->thin;
  for (int f = 0; f < 6; f++) {
    if (g->shed_m[f] == 0) continue;
    const int ax = f / 2;
    const mjtNum sgn = f % 2 ? 1 : -1;
    mjtNum c[3] = {0, 0, 0}, V[3];
    c[ax] = sgn * size[ax];
    v_cross(V, wl, c);
    v_add(V, ul);
    const mjtNum u = -sgn * V[ax], w = V[t];
    if (u <= 0) continue;
    const mjtNum smw = g->shed_m[f] * (u >= fabs(w) ? w : mju_sign(w) * u);  // s m w
    mjtNum F[3] = {0, 0, 0}, T[3];
    F[ax] = -sgn * 0.5 * smw * w;
    F[t] = -smw * u;
    v_cross(T, c, F);
    v_add(Fl, F);
    v_add(Tl, T);
  }
}
