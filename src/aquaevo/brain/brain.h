// aquaevo.brain: what plugin.c (the network, the plugin's callbacks) and cpg.c (the steering
// CPG) share: the limits, the plugin_state header, the configuration read from the model.
#ifndef AQUAEVO_BRAIN_H_
#define AQUAEVO_BRAIN_H_

#include <mujoco/mujoco.h>

#define AB_NAME "aquaevo.brain"
#define AB_MAX_ACT 16
#define AB_MAX_SENSOR 8
#define AB_MAX_IN (7 * AB_MAX_ACT + 4 * AB_MAX_SENSOR)
#define AB_MAX_HIDDEN 1024
#define AB_MAX_OUT (2 * AB_MAX_ACT)

// plugin_state header (plugin.c's top comment gives the whole layout)
enum {
  S_STEP = 0, S_TIME0, S_FIT, S_DIV, S_FIT_P, S_DIV_P, S_TICKS, S_PHASE
};

typedef struct {
  int nact, nsensor, nin, nhidden, nout, biases, substeps, normalize, external;
  int cpg;                      // 1: the steering CPG instead of the network (header)
  int nslot;                    // the network's actuator slots (>= nact; default nact)
  int slot[AB_MAX_ACT];         // each actuator's slot (default: its index)
  int position[AB_MAX_ACT];     // 1: a position servo (its angle set by the network)
  mjtNum position_time;         // s: a position servo's approach time constant
  int nparam;
  mjtNum light[3], r_max, omega_max, max_speed, limit_brake;
  int light_mocap;              // -1: the constant light; else the mocap body holding the light
  int act_dof[AB_MAX_ACT];      // the actuated hinge's dof
  int act_qpos[AB_MAX_ACT];     // its qpos address
  int act_limited[AB_MAX_ACT];  // 1: the joint has a range, which the servo guard respects
  mjtNum act_range[2 * AB_MAX_ACT];  // rad: the joint's range (lo, hi)
  int act_child[AB_MAX_ACT];    // body the joint moves
  int act_parent[AB_MAX_ACT];   // its parent body
  mjtNum angle_scale[AB_MAX_ACT];  // rad: the joint's limit (pi if unlimited), with normalize
  mjtNum angle_limit[AB_MAX_ACT];  // rad: the joint's limit, max(|lo|, |hi|) (0 if unlimited)
  int sensor_site[AB_MAX_SENSOR];
} abConfig;

// the light's position in this simulation
static inline const mjtNum* ab_light(const abConfig* c, const mjData* d) {
  return c->light_mocap >= 0 ? d->mocap_pos + 3 * c->light_mocap : c->light;
}

// the steering CPG (cpg.c): its inputs (u, v) into x, and its control step into plugin_state st
void ab_cpg_inputs(const abConfig* c, const mjModel* m, const mjData* d, mjtNum* x);
void ab_cpg_step(const abConfig* c, const mjModel* m, const mjData* d, mjtNum* st, mjtNum dt);

#endif  // AQUAEVO_BRAIN_H_
