// The water's wrench on each body, read from outside the engine (aquaevo._native.plugin_wrenches,
// through ctypes): a replay draws the forces with the plugin's own numbers.
//
// The wrench is computed again from d's state by the code the plugin's compute runs
// (aq_geom_wrench, geom after geom in the same order), so that it equals, bit for bit, the force
// and torque the plugin applies at that state (mj_applyFT at the body's centre of mass). Nothing is
// kept between steps and nothing in d is written: reading it changes no simulated result.

#include <string.h>

#include <mujoco/mujoco.h>

#include "water.h"

// Fills out (nbody x 6: force in N, then torque in N m about d->xipos of the body, world frame)
// with the wrench of every aquaevo.water instance of m on each body at d's state; the added mass's
// forces are not part of it (their acceleration terms live in the mass matrix). d must hold the
// positions and velocities of one state (mj_forward, or mj_kinematics, mj_comPos and mj_comVel).
// Returns the number of water instances summed: 0 where m has none, or where mj_passive calls no
// plugin (springs and dampers both disabled), and out is then zeros.
int aq_water_wrenches(const mjModel* m, const mjData* d, mjtNum* out) {
  memset(out, 0, 6 * (size_t)m->nbody * sizeof(mjtNum));
  int slot = -1;
  if (!mjp_getPlugin(AQ_PLUGIN_NAME, &slot)) return 0;
  if ((m->opt.disableflags & mjDSBL_SPRING) && (m->opt.disableflags & mjDSBL_DAMPER)) return 0;
  int gravity_on = !(m->opt.disableflags & mjDSBL_GRAVITY);
  int found = 0;
  for (int instance = 0; instance < m->nplugin; instance++) {
    const aqWater* W = (const aqWater*)d->plugin_data[instance];
    if (m->plugin[instance] != slot || !W) continue;
    found++;
    for (int i = 0; i < W->ngeom; i++) {
      int b = W->geom[i].body;
      aq_geom_wrench(W, m, d, W->geom + i, d->xipos + 3 * b, gravity_on, out + 6 * b,
                     out + 6 * b + 3);
    }
  }
  return found;
}
