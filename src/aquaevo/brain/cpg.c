// aquaevo.brain's steering CPG (config key `cpg`; plugin.c's top comment and docs/explanation/brains.md,
// "The steering CPG"): no network, one travelling wave whose every servo's bend and beat the
// light's bearing u and elevation v steer.

#include <math.h>
#include <string.h>

#include <mujoco/mujoco.h>

#include "brain.h"

// the steering CPG's inputs: the light's bearing over pi and its elevation over pi/2, seen from
// the eyes' mean in the frame of the first eye's body (the head)
void ab_cpg_inputs(const abConfig* c, const mjModel* m, const mjData* d, mjtNum* x) {
  mjtNum eye[3] = {0, 0, 0}, dir[3], loc[3];
  for (int j = 0; j < c->nsensor; j++) {
    for (int a = 0; a < 3; a++) eye[a] += d->site_xpos[3 * c->sensor_site[j] + a] / c->nsensor;
  }
  const mjtNum* light = ab_light(c, d);
  for (int a = 0; a < 3; a++) dir[a] = light[a] - eye[a];
  mju_mulMatTVec3(loc, d->xmat + 9 * m->site_bodyid[c->sensor_site[0]], dir);
  x[0] = atan2(loc[2], loc[0]) / mjPI;
  x[1] = atan2(loc[1], sqrt(loc[0] * loc[0] + loc[2] * loc[2])) / (0.5 * mjPI);
}

// the steering CPG's control step (header): targets, feed-forward speeds, the next phase
void ab_cpg_step(const abConfig* c, const mjModel* m, const mjData* d, mjtNum* st, mjtNum dt) {
  const int n = c->nact, ns = c->nslot;
  const mjtNum* g = d->userdata;
  const mjtNum* A = g;
  const mjtNum* B = g + ns;
  const mjtNum* Ky = g + 2 * ns;
  const mjtNum* Kp = g + 3 * ns;
  const mjtNum* Ka = g + 4 * ns;
  const mjtNum* phi = g + 5 * ns + 1;
  mjtNum* phase = st + S_PHASE;
  mjtNum* phase_p = phase + n;
  mjtNum* R = phase + 2 * n;
  mjtNum* Omega = R + n;
  mjtNum* target = Omega + n;
  mjtNum* out = target + n + 1;
  mjtNum* x = out + c->nout;
  ab_cpg_inputs(c, m, d, x);
  const mjtNum w = c->omega_max * 0.5 * (tanh(g[5 * ns]) + 1);
  memset(out, 0, c->nout * sizeof(mjtNum));
  for (int i = 0; i < n; i++) {
    const int s = c->slot[i];
    const mjtNum p = phase[i] + phi[s];
    const mjtNum a = A[s] + Ka[s] * x[0];
    const mjtNum t = tanh(a * sin(p) + B[s] + Ky[s] * x[0] + Kp[s] * x[1]);
    mjtNum f = c->angle_limit[i] * (1 - t * t) * a * w * cos(p);
    if (f > c->r_max) f = c->r_max;
    if (f < -c->r_max) f = -c->r_max;
    out[2 * s] = t;
    out[2 * s + 1] = f;
    R[i] = a;
    Omega[i] = w;
    target[i] = c->angle_limit[i] * t;
    phase_p[i] = phase[i] + w * dt;
  }
}
