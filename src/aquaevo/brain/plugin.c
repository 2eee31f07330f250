// aquaevo.brain: the paper's neural controller as a MuJoCo engine plugin (Nakamura et al. 2009,
// section 3, table 1, eq. 3), plus the task's accumulated fitness (eq. 4).
//
// Every `substeps` physics steps (one control step, 1/60 s by default) it reads the creature's
// state, evaluates a 3-layer feed-forward network whose parameters are the simulation's own
// mjData.userdata (so that a batch of simulations of one model can hold a population), and sets
// each actuator's control (a velocity servo's target joint speed):
//   inputs (n_in = 7 n_act + 4 n_sensor): per actuator the relative rotation vector (3) and
//     relative angular velocity (3) of the two bodies its joint joins (child rest frame); per
//     actuator its initial phase phi_i; per sensor sin/cos of theta_alpha and theta_beta
//   hidden = tanh(x W1 [+ b1]),  out = tanh(hidden W2 [+ b2])        (W1: n_in x n_hidden)
//   R_i = r_max (out_2i + 1) / 2,  Omega_i = omega_max (out_2i+1 + 1) / 2
//   target_i = R_i sin(phase_i + phi_i),  then phase_i += Omega_i * control_dt
// and adds sum_j |light - sensor_j| to the fitness.  The light is the config key `light` (a
// constant of the model), or, with `light_body`, the named mocap body's mocap_pos: state of each
// simulation, so that one batch can hold a population times several lights.  Genome layout
// (userdata):
//   [W1 (n_in*n_hidden, row-major), b1 (n_hidden, if biases), W2 (n_hidden*n_out), b2 (n_out, if
//    biases), phi (n_act)]
// With the config keys `nslot` = N and `slots` (one slot in [0, N) per actuator, in actuator
// order) the network is sized for N actuators (n_act above reads N: inputs, outputs, phases)
// and actuator i uses slot slots[i]; an empty slot's inputs are 0 and its outputs unused. So
// bodies with different numbers of servos share one genome (co-evolution); the defaults (N =
// the model's actuators, actuator i in slot i) are the same network, bit for bit.
// With the config key `cpg` = 1 there is no network: a central pattern generator with a steering
// law (docs/explanation/brains.md, "The steering CPG") drives every servo as a position servo. Its inputs
// are the light's bearing u = alpha / pi in [-1, 1] (alpha = atan2(d_z, d_x), d the light from
// the eyes' mean in the head's frame) and its elevation v = atan2(d_y, |d_xz|) / (pi / 2), and
//   target_i = L_i tanh(z_i),  z_i = a_s sin(phase + phi_s) + B_s + Ky_s u + Kp_s v  (s: slot)
//   a_s = A_s + Ka_s u (the wave's amplitude, steered too)
//   feed-forward speed f_i = L_i (1 - tanh^2 z_i) a_s Omega cos(phase + phi_s), within +-r_max
//   Omega = omega_max (tanh(g) + 1) / 2, one frequency for all;  phase += Omega * control_dt
// and at every physics step command_i = f_i + (target_i - q_i) / position_time (then the guard),
// L_i the joint's limit. Genome: [A, B, Ky, Kp, Ka (nslot each), g, phi (nslot)];
// "out" holds (tanh z_i, f_i) per slot and "x" (u, v).
// With the config key `external` = 1 the network is outside (a Gymnasium agent's policy): userdata
// holds [out (n_out, the network's outputs in [-1, 1], interleaved R, Omega per actuator), phi
// (n_act)], and everything else (inputs, mapping, oscillators, guard, fitness) is the same code.
//
// All per-episode state lives in plugin_state, so that mujoco.batch (whose simulations share
// plugin_data) and mj_getState/mj_setState see it.  A control step computes "pending" values from
// "committed" ones and advance() commits them, so extra mj_forward calls (a renderer's, RK4's
// stages) never change the episode.
//
// plugin_state layout (doubles), n = n_act:
//   0 step        physics steps taken since reset
//   1 time0       d->time at the start of the current step (RK4 stages run at other times)
//   2 fitness     committed sum of sensor distances over past control steps
//   3 diverged    committed flag (1: state was not finite or too fast at some control step)
//   4 fitness_p   pending: fitness including the current control step
//   5 diverged_p  pending flag
//   6 ticks       number of control steps evaluated (pending)
//   7 .. 7+n      committed phases;   7+n .. 7+2n pending phases
//   7+2n ..       R (n), Omega (n), target (n) of the current control step
//   7+5n          dist: the current control step's term of eq. (4), sum_j |light - sensor_j|
//   7+5n+1 ..     out (n_out = 2 nslot, 2n by default): the network's raw outputs of the
//                 current control step
//   7+5n+1+n_out  x (n_in): its inputs (table 1, scaled as fed to the network)

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <mujoco/mujoco.h>

#include "brain.h"

static const char* const ab_attributes[] = {
  "sensors", "light", "substeps", "r_max", "omega_max", "hidden", "biases", "max_speed",
  "normalize", "limit_brake", "light_body", "external", "slots", "nslot", "position",
  "position_time", "cpg",
};
#define AB_NATTRIBUTE ((int)(sizeof(ab_attributes) / sizeof(ab_attributes[0])))

//---------------------------------- configuration -------------------------------------------------

static const char* ab_str(const mjModel* m, int instance, const char* key) {
  const char* s = mj_getPluginConfig(m, instance, key);
  if (!s) return NULL;
  while (*s == ' ' || *s == '\t') s++;
  return *s ? s : NULL;
}

static mjtNum ab_number(const mjModel* m, int instance, const char* key, mjtNum dflt, mjtNum lo) {
  const char* s = ab_str(m, instance, key);
  if (!s) return dflt;
  char* end = NULL;
  double x = strtod(s, &end);
  while (end && (*end == ' ' || *end == '\t')) end++;
  if (end == s || (end && *end) || !isfinite(x) || x < lo) {
    mju_error("%s: config key '%s' must be a finite number >= %g, got '%s'", AB_NAME, key, lo, s);
  }
  return x;
}

static int ab_integer(const mjModel* m, int instance, const char* key, int dflt, int lo, int hi) {
  mjtNum x = ab_number(m, instance, key, dflt, lo);
  if (x != floor(x) || x > hi) {
    mju_error("%s: config key '%s' must be an integer in [%d, %d], got '%s'", AB_NAME, key, lo, hi,
              ab_str(m, instance, key));
  }
  return (int)x;
}

// with_actuators: also resolve the actuators' joints (not yet compiled when nstate runs)
static void ab_read_config(const mjModel* m, int instance, abConfig* c, int with_actuators) {
  memset(c, 0, sizeof(*c));

  // actuators: every actuator of the model, in order, each on a hinge joint
  c->nact = (int)m->nu;
  if (c->nact < 1 || c->nact > AB_MAX_ACT) {
    mju_error("%s: the model must have 1 to %d actuators (one per hinge the brain drives), has %d",
              AB_NAME, AB_MAX_ACT, c->nact);
  }
  for (int i = 0; with_actuators && i < c->nact; i++) {
    int jnt = m->actuator_trnid[2 * i];
    if (m->actuator_trntype[i] != mjTRN_JOINT || jnt < 0 || m->jnt_type[jnt] != mjJNT_HINGE) {
      const char* name = mj_id2name(m, mjOBJ_ACTUATOR, i);
      mju_error("%s: actuator '%s' (id %d) must act on a hinge joint", AB_NAME,
                name ? name : "(unnamed)", i);
    }
    c->act_dof[i] = m->jnt_dofadr[jnt];
    c->act_qpos[i] = m->jnt_qposadr[jnt];
    c->act_limited[i] = m->jnt_limited[jnt] ? 1 : 0;
    c->act_range[2 * i] = m->jnt_range[2 * jnt];
    c->act_range[2 * i + 1] = m->jnt_range[2 * jnt + 1];
    c->angle_scale[i] = mjPI;
    c->angle_limit[i] = 0;
    if (m->jnt_limited[jnt]) {
      mjtNum lim = fmax(fabs(m->jnt_range[2 * jnt]), fabs(m->jnt_range[2 * jnt + 1]));
      if (lim > 0) c->angle_scale[i] = lim;
      c->angle_limit[i] = lim;
    }
    c->act_child[i] = m->jnt_bodyid[jnt];
    c->act_parent[i] = m->body_parentid[c->act_child[i]];
  }

  // sensors: site names
  const char* s = ab_str(m, instance, "sensors");
  if (!s) mju_error("%s: config key 'sensors' (space-separated site names) is required", AB_NAME);
  while (*s) {
    char name[256];
    int len = 0;
    while (s[len] && s[len] != ' ' && s[len] != '\t' && s[len] != ',') len++;
    if (len >= (int)sizeof(name)) len = sizeof(name) - 1;
    memcpy(name, s, len);
    name[len] = 0;
    int id = mj_name2id(m, mjOBJ_SITE, name);
    if (id < 0) {
      mju_error("%s: config key 'sensors' names site '%s', which the model does not have",
                AB_NAME, name);
    }
    if (c->nsensor == AB_MAX_SENSOR) mju_error("%s: at most %d sensors", AB_NAME, AB_MAX_SENSOR);
    c->sensor_site[c->nsensor++] = id;
    s += len;
    while (*s == ' ' || *s == '\t' || *s == ',') s++;
  }

  // light position
  const char* l = ab_str(m, instance, "light");
  c->light[0] = 5.5;
  c->light[1] = 5.0;
  c->light[2] = 0.0;
  if (l) {
    char* end = NULL;
    const char* p = l;
    for (int k = 0; k < 3; k++) {
      c->light[k] = strtod(p, &end);
      if (end == p || !isfinite(c->light[k])) {
        mju_error("%s: config key 'light' must be three numbers (x y z, m), got '%s'", AB_NAME, l);
      }
      p = end;
    }
    while (*p == ' ' || *p == '\t') p++;
    if (*p) mju_error("%s: config key 'light' must be three numbers (x y z, m), got '%s'", AB_NAME, l);
  }

  c->light_mocap = -1;
  const char* lb = ab_str(m, instance, "light_body");
  if (lb && *lb) {
    int body = mj_name2id(m, mjOBJ_BODY, lb);
    if (body < 0 || m->body_mocapid[body] < 0) {
      mju_error("%s: config key 'light_body' must name a mocap body, got '%s'", AB_NAME, lb);
    }
    c->light_mocap = m->body_mocapid[body];
  }

  c->substeps = ab_integer(m, instance, "substeps", 8, 1, 1000000);
  c->r_max = ab_number(m, instance, "r_max", 12.0, 0);
  c->omega_max = ab_number(m, instance, "omega_max", 4 * mjPI, 0);
  c->max_speed = ab_number(m, instance, "max_speed", 1000.0, 0);
  c->biases = ab_integer(m, instance, "biases", 0, 0, 1);
  c->normalize = ab_integer(m, instance, "normalize", 1, 0, 1);
  c->limit_brake = ab_number(m, instance, "limit_brake", 0.0, 0);
  // slots: a network sized for nslot actuators drives these nact, actuator i in slot[i] (its
  // joint inputs, phase input, outputs and phase gene); an empty slot's inputs are 0 and its
  // outputs unused, so that bodies with fewer servos share one genome length
  c->nslot = ab_integer(m, instance, "nslot", c->nact, c->nact, AB_MAX_ACT);
  const char* sl = ab_str(m, instance, "slots");
  int used = 0;
  for (int i = 0; i < c->nact; i++) {
    if (!sl) {
      c->slot[i] = i;
      continue;
    }
    char* end = NULL;
    long v = strtol(sl, &end, 10);
    if (end == sl || v < 0 || v >= c->nslot || (used >> v) & 1) {
      mju_error("%s: config key 'slots' must give each of the %d actuators a distinct slot in "
                "[0, %d), got '%s'", AB_NAME, c->nact, c->nslot, ab_str(m, instance, "slots"));
    }
    used |= 1 << v;
    c->slot[i] = (int)v;
    sl = end;
    while (*sl == ' ' || *sl == '\t' || *sl == ',') sl++;
  }
  if (sl && *sl) {
    mju_error("%s: config key 'slots' must give each of the %d actuators a distinct slot in "
              "[0, %d), got '%s'", AB_NAME, c->nact, c->nslot, ab_str(m, instance, "slots"));
  }
  // position servos: these actuators' first output sets the joint's angle (out x its limit) and
  // the servo closes in on it with time constant position_time; their second output is unused
  c->position_time = ab_number(m, instance, "position_time", 0.1, 0);
  const char* ps = ab_str(m, instance, "position");
  while (ps && *ps) {
    char* end = NULL;
    long v = strtol(ps, &end, 10);
    if (end == ps || v < 0 || v >= c->nact || (*end && *end != ' ' && *end != ',' &&
                                               *end != '\t')) {
      mju_error("%s: config key 'position' must list actuator indices in [0, %d), got '%s'",
                AB_NAME, c->nact, ab_str(m, instance, "position"));
    }
    c->position[v] = 1;
    ps = end;
    while (*ps == ' ' || *ps == ',' || *ps == '\t') ps++;
  }
  for (int i = 0; with_actuators && i < c->nact; i++) {
    if (c->position[i] && !c->act_limited[i]) {
      const char* name = mj_id2name(m, mjOBJ_ACTUATOR, i);
      mju_error("%s: actuator '%s' is a position servo ('position'), so its joint needs a "
                "range (limited)", AB_NAME, name ? name : "(unnamed)");
    }
    if (c->position[i] && !(c->position_time > 0)) {
      mju_error("%s: config key 'position_time' must be > 0 with position servos", AB_NAME);
    }
  }
  c->cpg = ab_integer(m, instance, "cpg", 0, 0, 1);
  c->nin = c->cpg ? 2 : 7 * c->nslot + 4 * c->nsensor;
  c->nout = 2 * c->nslot;
  c->nhidden = ab_integer(m, instance, "hidden", 2 * c->nin, 1, AB_MAX_HIDDEN);
  c->external = ab_integer(m, instance, "external", 0, 0, 1);
  if (c->cpg && (c->external || ab_str(m, instance, "position"))) {
    mju_error("%s: config key 'cpg' drives every servo itself: it takes neither 'external' nor "
              "'position'", AB_NAME);
  }
  if (c->cpg && !(c->position_time > 0)) {
    mju_error("%s: config key 'position_time' must be > 0 with 'cpg'", AB_NAME);
  }
  for (int i = 0; c->cpg && with_actuators && i < c->nact; i++) {
    if (!c->act_limited[i] || !(c->angle_limit[i] > 0)) {
      const char* name = mj_id2name(m, mjOBJ_ACTUATOR, i);
      mju_error("%s: with 'cpg' every servo's joint needs a range (limited); actuator '%s' has "
                "none", AB_NAME, name ? name : "(unnamed)");
    }
  }
  c->nparam = c->cpg        ? 6 * c->nslot + 1
              : c->external ? c->nout + c->nslot
                            : c->nin * c->nhidden + c->nhidden * c->nout + c->nslot +
                                  (c->biases ? c->nhidden + c->nout : 0);
  if (with_actuators && m->nuserdata < c->nparam) {
    mju_error("%s: the genome needs %d userdata slots (nuserdata), the model has %d", AB_NAME,
              c->nparam, (int)m->nuserdata);
  }
}

//---------------------------------- the controller ------------------------------------------------

// the network's inputs, table 1
static void ab_inputs(const abConfig* c, const mjModel* m, const mjData* d, const mjtNum* phi,
                      mjtNum* x) {
  if (c->nslot > c->nact) memset(x, 0, 7 * c->nslot * sizeof(mjtNum));  // the empty slots
  for (int i = 0; i < c->nact; i++) {
    int k = 6 * c->slot[i];
    int ch = c->act_child[i], pa = c->act_parent[i];
    // relative rotation of the child from its rest pose relative to the parent
    mjtNum qinv[4], qrel[4], q0inv[4], q[4], rotvec[3];
    mju_negQuat(qinv, d->xquat + 4 * pa);
    mju_mulQuat(qrel, qinv, d->xquat + 4 * ch);
    mju_negQuat(q0inv, m->body_quat + 4 * ch);
    mju_mulQuat(q, q0inv, qrel);
    mju_quat2Vel(rotvec, q, 1);
    // relative angular velocity, in the child's frame
    mjtNum wrel[3], wloc[3];
    for (int a = 0; a < 3; a++) wrel[a] = d->cvel[6 * ch + a] - d->cvel[6 * pa + a];
    mju_mulMatTVec3(wloc, d->xmat + 9 * ch, wrel);
    // normalize: angles over the joint's limit, angular velocities over r_max (both ~[-1, 1])
    mjtNum sa = c->normalize ? 1 / c->angle_scale[i] : 1;
    mjtNum sw = c->normalize && c->r_max > 0 ? 1 / c->r_max : 1;
    for (int a = 0; a < 3; a++) x[k++] = rotvec[a] * sa;
    for (int a = 0; a < 3; a++) x[k++] = wloc[a] * sw;
  }
  for (int i = 0; i < c->nact; i++) {
    // normalize: the phase wrapped to [-pi, pi), over pi
    const mjtNum p = phi[c->slot[i]];
    x[6 * c->nslot + c->slot[i]] = c->normalize
        ? (p - 2 * mjPI * floor(p / (2 * mjPI) + 0.5)) / mjPI : p;
  }
  int k = 7 * c->nslot;
  for (int j = 0; j < c->nsensor; j++) {
    int site = c->sensor_site[j];
    int body = m->site_bodyid[site];
    mjtNum dir[3], loc[3];
    const mjtNum* light = ab_light(c, d);
    for (int a = 0; a < 3; a++) dir[a] = light[a] - d->site_xpos[3 * site + a];
    mju_mulMatTVec3(loc, d->xmat + 9 * body, dir);  // in the sensor body's frame
    mjtNum alpha = atan2(loc[2], loc[0]);  // horizontal plane: forward x, across z
    mjtNum beta = atan2(loc[1], loc[0]);   // frontal (vertical) plane: forward x, up y
    x[k++] = sin(alpha);
    x[k++] = cos(alpha);
    x[k++] = sin(beta);
    x[k++] = cos(beta);
  }
}

// out = tanh(tanh(x W1 + b1) W2 + b2); the inner loops run across a row of W (independent sums,
// each in input order), which the compiler vectorises without reassociating any sum
static void ab_network(const abConfig* c, const mjtNum* genome, const mjtNum* x, mjtNum* out) {
  const int nin = c->nin, nh = c->nhidden, no = c->nout;
  const mjtNum* W1 = genome;
  const mjtNum* b1 = W1 + nin * nh;
  const mjtNum* W2 = b1 + (c->biases ? nh : 0);
  const mjtNum* b2 = W2 + nh * no;
  mjtNum h[AB_MAX_HIDDEN];
  if (c->biases) {
    memcpy(h, b1, nh * sizeof(mjtNum));
  } else {
    memset(h, 0, nh * sizeof(mjtNum));
  }
  for (int i = 0; i < nin; i++) {
    const mjtNum xi = x[i];
    const mjtNum* row = W1 + i * nh;
    for (int j = 0; j < nh; j++) h[j] += xi * row[j];
  }
  for (int j = 0; j < nh; j++) h[j] = tanh(h[j]);
  mjtNum o[AB_MAX_OUT];
  if (c->biases) {
    memcpy(o, b2, no * sizeof(mjtNum));
  } else {
    memset(o, 0, no * sizeof(mjtNum));
  }
  for (int j = 0; j < nh; j++) {
    const mjtNum hj = h[j];
    const mjtNum* row = W2 + j * no;
    for (int k = 0; k < no; k++) o[k] += hj * row[k];
  }
  for (int k = 0; k < no; k++) out[k] = tanh(o[k]);
}

static int ab_state_ok(const abConfig* c, const mjModel* m, const mjData* d) {
  for (int i = 0; i < m->nq; i++) {
    if (!isfinite(d->qpos[i])) return 0;
  }
  for (int i = 0; i < m->nv; i++) {
    if (!isfinite(d->qvel[i]) || fabs(d->qvel[i]) > c->max_speed) return 0;
  }
  return 1;
}

// one control step: reads committed state, writes pending state and the controls
static void ab_control_step(const abConfig* c, const mjModel* m, mjData* d, mjtNum* st) {
  const int n = c->nact;
  const mjtNum* genome = d->userdata;
  const mjtNum* phi = genome + (c->nparam - c->nslot);  // one phase per slot
  mjtNum* phase = st + S_PHASE;
  mjtNum* phase_p = phase + n;
  mjtNum* R = phase + 2 * n;
  mjtNum* Omega = R + n;
  mjtNum* target = Omega + n;
  mjtNum dt = c->substeps * m->opt.timestep;

  int ok = ab_state_ok(c, m, d);
  st[S_DIV_P] = (st[S_DIV] != 0 || !ok) ? 1 : 0;
  mjtNum dist = 0;
  const mjtNum* light = ab_light(c, d);
  for (int j = 0; j < c->nsensor; j++) {
    const mjtNum* p = d->site_xpos + 3 * c->sensor_site[j];
    mjtNum dx = light[0] - p[0], dy = light[1] - p[1], dz = light[2] - p[2];
    dist += sqrt(dx * dx + dy * dy + dz * dz);
  }
  st[S_FIT_P] = st[S_FIT] + dist;
  target[n] = dist;  // (the slot after target)
  st[S_TICKS] = floor(st[S_STEP] / c->substeps) + 1;

  if (!ok) {  // a diverged simulation: hold still rather than feed NaN to the network
    for (int i = 0; i < n; i++) {
      R[i] = Omega[i] = target[i] = 0;
      phase_p[i] = phase[i];
    }
    if (c->cpg) memset(target + n + 1, 0, c->nout * sizeof(mjtNum));  // no feed-forward
    return;
  }
  if (c->cpg) {
    ab_cpg_step(c, m, d, st, dt);
    return;
  }
  mjtNum* out = target + n + 1;
  mjtNum* x = out + c->nout;
  ab_inputs(c, m, d, phi, x);
  if (c->external) {  // the outputs come from outside, in [-1, 1] like tanh's
    for (int k = 0; k < c->nout; k++) out[k] = genome[k];
  } else {
    ab_network(c, genome, x, out);
  }
  for (int i = 0; i < n; i++) {
    const int sl = c->slot[i];
    if (c->position[i]) {  // the joint angle the servo holds: out x the joint's limit (rad)
      R[i] = Omega[i] = 0;
      target[i] = out[2 * sl] * c->angle_limit[i];
      phase_p[i] = phase[i];
      continue;
    }
    R[i] = c->r_max * 0.5 * (out[2 * sl] + 1);
    Omega[i] = c->omega_max * 0.5 * (out[2 * sl + 1] + 1);
    target[i] = R[i] * sin(phase[i] + phi[sl]);
    phase_p[i] = phase[i] + Omega[i] * dt;
  }
}

// every physics step (and every RK4 stage): the servo's command is the control step's target,
// except that towards a joint limit it may ask at most (distance to the limit) / limit_brake: the
// joint then closes in on its limit exponentially (time constant limit_brake) and never drives
// into it, so the soft limit constraint, whose give depends on the timestep, stays out of the
// gait. A continuous (Lipschitz) function of the joint angle, evaluated inside the continuous
// dynamics, so that it converges as the timestep shrinks. limit_brake = 0: the paper's literal
// servo, the target as it is.
// With the CPG every servo is a position servo with its feed-forward speed (out's odd entries).
static void ab_servo_commands(const abConfig* c, const mjData* d, const mjtNum* target,
                              mjtNum* ctrl) {
  const mjtNum* out = target + c->nact + 1;
  for (int i = 0; i < c->nact; i++) {
    mjtNum q = d->qpos[c->act_qpos[i]];
    // a position servo: the speed that closes on its angle with time constant position_time
    mjtNum u = c->cpg           ? out[2 * c->slot[i] + 1] + (target[i] - q) / c->position_time
               : c->position[i] ? (target[i] - q) / c->position_time
                                : target[i];
    if (c->limit_brake > 0 && c->act_limited[i] && isfinite(q)) {  // a diverged state: as it is
      mjtNum up = (c->act_range[2 * i + 1] - q) / c->limit_brake;
      mjtNum down = (c->act_range[2 * i] - q) / c->limit_brake;
      if (u > up) u = up;
      if (u < down) u = down;
    }
    ctrl[i] = u;
  }
}

//---------------------------------- plugin callbacks ----------------------------------------------

static int ab_nstate(const mjModel* m, int instance) {
  abConfig c;
  ab_read_config(m, instance, &c, 0);  // refuses a bad config at compile time
  return S_PHASE + 5 * c.nact + 1 + c.nout + c.nin;
}

static int ab_init(const mjModel* m, mjData* d, int instance) {
  abConfig* c = (abConfig*)malloc(sizeof(abConfig));
  if (!c) return -1;
  ab_read_config(m, instance, c, 1);
  d->plugin_data[instance] = (uintptr_t)c;
  return 0;
}

static void ab_destroy(mjData* d, int instance) {
  free((void*)d->plugin_data[instance]);
  d->plugin_data[instance] = 0;
}

static void ab_copy(mjData* dest, const mjModel* m, const mjData* src, int instance) {
  (void)src;
  ab_destroy(dest, instance);
  ab_init(m, dest, instance);
}

static void ab_reset(const mjModel* m, mjtNum* plugin_state, void* plugin_data, int instance) {
  mju_zero(plugin_state, m->plugin_statenum[instance]);
}

static void ab_compute(const mjModel* m, mjData* d, int instance, int capability_bit) {
  (void)capability_bit;
  const abConfig* c = (const abConfig*)d->plugin_data[instance];
  mjtNum* st = d->plugin_state + m->plugin_stateadr[instance];
  if (!c) return;
  // the control step runs at the start of a step only, never at RK4's intermediate stages
  if (d->time == st[S_TIME0] && (long)st[S_STEP] % c->substeps == 0) ab_control_step(c, m, d, st);
  // the guard is part of the servo's continuous dynamics: at every stage, from that stage's angles
  // (held over RK4's stages it would be a zero-order hold, first order in dt)
  ab_servo_commands(c, d, st + S_PHASE + 4 * c->nact, d->ctrl);
}

static void ab_advance(const mjModel* m, mjData* d, int instance) {
  const abConfig* c = (const abConfig*)d->plugin_data[instance];
  mjtNum* st = d->plugin_state + m->plugin_stateadr[instance];
  if (!c) return;
  long step = (long)st[S_STEP];
  if (step % c->substeps == 0) {  // the control step just taken: commit it
    st[S_FIT] = st[S_FIT_P];
    st[S_DIV] = st[S_DIV_P];
    memcpy(st + S_PHASE, st + S_PHASE + c->nact, c->nact * sizeof(mjtNum));
  }
  st[S_STEP] = step + 1;
  st[S_TIME0] = d->time;
}

mjPLUGIN_LIB_INIT(aquaevo_brain) {
  mjpPlugin plugin;
  mjp_defaultPlugin(&plugin);
  plugin.name = AB_NAME;
  plugin.capabilityflags = mjPLUGIN_PASSIVE;  // runs in mj_passive, before actuation reads ctrl
  plugin.nattribute = AB_NATTRIBUTE;
  plugin.attributes = ab_attributes;
  plugin.nstate = ab_nstate;
  plugin.init = ab_init;
  plugin.destroy = ab_destroy;
  plugin.copy = ab_copy;
  plugin.reset = ab_reset;
  plugin.compute = ab_compute;
  plugin.advance = ab_advance;
  mjp_registerPlugin(&plugin);
}
