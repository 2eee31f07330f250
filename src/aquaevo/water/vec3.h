// Small 3-vector helpers of the aquaevo.water plugin, inlined: the library's mju_* equivalents are
// calls across the shared-library boundary, and the face loop makes dozens of them per face.
#ifndef AQUAEVO_WATER_VEC3_H
#define AQUAEVO_WATER_VEC3_H

#include <math.h>

#include <mujoco/mujoco.h>


static inline void v_copy(mjtNum r[3], const mjtNum a[3]) {
  r[0] = a[0];
  r[1] = a[1];
  r[2] = a[2];
}
static inline void v_add(mjtNum r[3], const mjtNum a[3]) {
  r[0] += a[0];
  r[1] += a[1];
  r[2] += a[2];
}
static inline void v_addscl(mjtNum r[3], const mjtNum a[3], mjtNum s) {
  r[0] += s * a[0];
  r[1] += s * a[1];
  r[2] += s * a[2];
}
static inline void v_scl(mjtNum r[3], const mjtNum a[3], mjtNum s) {
  r[0] = s * a[0];
  r[1] = s * a[1];
  r[2] = s * a[2];
}
static inline void v_sub(mjtNum r[3], const mjtNum a[3], const mjtNum b[3]) {
  r[0] = a[0] - b[0];
  r[1] = a[1] - b[1];
  r[2] = a[2] - b[2];
}
static inline mjtNum v_dot(const mjtNum a[3], const mjtNum b[3]) {
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}
static inline mjtNum v_norm(const mjtNum a[3]) { return sqrt(v_dot(a, a)); }
static inline void v_cross(mjtNum r[3], const mjtNum a[3], const mjtNum b[3]) {
  mjtNum x = a[1] * b[2] - a[2] * b[1];
  mjtNum y = a[2] * b[0] - a[0] * b[2];
  mjtNum z = a[0] * b[1] - a[1] * b[0];
  r[0] = x;
  r[1] = y;
  r[2] = z;
}
// r = R a, R row-major 3x3
static inline void v_mat(mjtNum r[3], const mjtNum R[9], const mjtNum a[3]) {
  mjtNum x = R[0] * a[0] + R[1] * a[1] + R[2] * a[2];
  mjtNum y = R[3] * a[0] + R[4] * a[1] + R[5] * a[2];
  mjtNum z = R[6] * a[0] + R[7] * a[1] + R[8] * a[2];
  r[0] = x;
  r[1] = y;
  r[2] = z;
}
// r = R^T a
static inline void v_matT(mjtNum r[3], const mjtNum R[9], const mjtNum a[3]) {
  mjtNum x = R[0] * a[0] + R[3] * a[1] + R[6] * a[2];
  mjtNum y = R[1] * a[0] + R[4] * a[1] + R[7] * a[2];
  mjtNum z = R[2] * a[0] + R[5] * a[1] + R[8] * a[2];
  r[0] = x;
  r[1] = y;
  r[2] = z;
}

#endif  // AQUAEVO_WATER_VEC3_H
