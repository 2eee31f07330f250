// The water's shared types: its settings, the faces it integrates over, the parts of faces other
// geoms cover, and what each translation unit offers the others.
#ifndef AQUAEVO_WATER_WATER_H_
#define AQUAEVO_WATER_WATER_H_

#include <mujoco/mujoco.h>

#define AQ_PLUGIN_NAME "aquaevo.water"

enum { AQ_DRAG_PRESSURE = 0, AQ_DRAG_PROJECTED = 1 };

typedef struct {
  mjtNum density;       // kg/m^3
  mjtNum cd_sphere;     // drag coefficients, dimensionless
  mjtNum cd_box;
  mjtNum cd_mesh;
  int drag;             // AQ_DRAG_*
  int exclude_mask;     // bit g set: geoms of group g feel no water
  mjtNum skin_friction; // C_f of the tangential stress 1/2 rho C_f |u_t| u_t (0: none)
  int occlusion;        // 1: the parts of faces covered by another geom of the tree feel no water
  int added_mass;       // 1: each body carries its geoms' added mass (Kirchhoff fluid)
  int shedding;         // 1: the boxes' trailing edges shed the water's lateral momentum
} aqConfig;

typedef struct {
  mjtNum v0[3], e1[3], e2[3], n[3];  // triangle frame in the geom frame (n outward)
  mjtNum p1x, p2x, p2y;              // 2-D vertices (0,0), (p1x,0), (p2x,p2y) in (e1,e2)
} aqTri;

#define AQ_COVER_MAXV 24  // vertices of a covered polygon (two clipped faces intersected)

// A convex part of one face of a geom that another geom of the same kinematic tree covers at the
// model's rest pose (qpos0), in the face's 2-D coordinates. sign = +1: subtracted from the face;
// -1: added back (where two covers of the face overlap: inclusion-exclusion over pairs).
typedef struct {
  int face;             // box: 2 axis + (side > 0); mesh: the triangle's index within the geom
  int sign;
  int np;
  mjtNum P[AQ_COVER_MAXV][2];
} aqCover;

typedef struct {
  int geom;
  int body;
  int type;             // mjGEOM_SPHERE, mjGEOM_BOX or mjGEOM_MESH
  mjtNum cd;
  mjtNum volume;        // m^3
  mjtNum cvol[3];       // centre of volume in the geom frame
  int tri_adr, tri_num; // mesh triangles in aqWater.tri
  int cover_adr, cover_num;  // its faces' covered parts in aqWater.cover, by face
  mjtNum am[3], ai[3];  // added mass (kg) along and added inertia (kg m^2) about its axes
  mjtNum shed_m[6][2];  // box: each face's shed added mass per length (kg/m) across its two
                        // other axes, (a + 1) % 3 then (a + 2) % 3 (0: sheds none)
} aqGeom;

typedef struct {
  aqConfig cfg;
  int ngeom;
  aqGeom* geom;
  int ntri;
  aqTri* tri;
  int ncover;
  aqCover* cover;
  mjtNum* scratch;      // added mass: (24 nv + 2 nv^2) numbers of work space
  mjtNum* M_after;      // d->M as the last passive stage left it (nC)
  int M_after_valid;
} aqWater;

// one face of a box (f = 2 axis + (side > 0)) or mesh triangle (f its index), geom frame
typedef struct {
  mjtNum c[3], e1[3], e2[3], n[3];  // face origin and axes, geom frame
  mjtNum P[4][2];                   // the face polygon in (e1, e2)
  int np;
} aqFace;

// occlusion.c: face f of geom g (0 for a degenerate triangle, which has none)
int aq_face_of(const aqWater* W, const mjModel* m, const aqGeom* g, int f, aqFace* out);

// occlusion.c: the covered parts of every face at the rest pose (fills W->cover and each geom's
// cover_adr, cover_num); returns 0, or -1 when out of memory
int aq_find_covers(const mjModel* m, aqWater* W);

// friction.c: the skin friction -kf |u_t| u_t over the rectangle [-a, a] x [-h, h] (16
// Gauss-Legendre points), or over the convex polygon P (np vertices) in the face
// plane (origin c, axes e1 e2, normal n, geom frame), times sign, added into F and into T (about
// the geom's origin); u and w: the relative velocity at the geom's origin and the angular
// velocity, geom frame
void aq_rect_friction(mjtNum kf, const mjtNum c[3], const mjtNum e1[3], const mjtNum e2[3],
                      const mjtNum n[3], mjtNum a, mjtNum h, const mjtNum u[3],
                      const mjtNum w[3], mjtNum F[3], mjtNum T[3]);
// friction.c: the same over face `face` (2 axis + (side > 0)) of a box of half sizes `size`, less
// the covered parts among cov[0..ncov) that belong to that face; box frame, the same numbers as
// aq_rect_friction and aq_polygon_friction to the last bit
void aq_box_face_friction(mjtNum kf, const mjtNum size[3], int face, const aqCover* cov,
                          int ncov, const mjtNum u[3], const mjtNum w[3], mjtNum F[3],
                          mjtNum T[3]);
void aq_polygon_friction(mjtNum kf, const mjtNum c[3], const mjtNum e1[3], const mjtNum e2[3],
                         const mjtNum n[3], const mjtNum P[][2], int np, mjtNum sign,
                         const mjtNum u[3], const mjtNum w[3], mjtNum F[3], mjtNum T[3]);

// added_mass.c: the geom's added mass and inertia (fills am, ai); the refusals (mju_error) of
// what cannot see the added mass (PGS, no-slip, sleeping) and of a simple body; the acceleration terms into d->M (factorised again) and the
// rest into qfrc_passive
void aq_added_mass_geom(const mjModel* m, aqGeom* g, mjtNum density);
void aq_added_mass_refuse_model(const mjModel* m);
void aq_added_mass_refuse_simple(const mjModel* m, int body);
void aq_added_mass(const mjModel* m, mjData* d, aqWater* W);

// plugin.c: the geom's buoyancy, drag, skin friction and shedding (not its added mass) added into
// the force F and the torque T about the point ref, world frame (what the plugin applies to its
// body); gravity_on: m->opt.gravity acts (buoyancy)
void aq_geom_wrench(const aqWater* W, const mjModel* m, const mjData* d, const aqGeom* g,
                    const mjtNum ref[3], int gravity_on, mjtNum F[3], mjtNum T[3]);

// wrench.c (exported): each body's water wrench at d's state, the plugin's own numbers
int aq_water_wrenches(const mjModel* m, const mjData* d, mjtNum* out);

// shedding.c: each box face's shed added mass per length (after the covers are found); the
// trailing edges' force and torque (about the geom's origin), geom frame, added into Fl and Tl
void aq_shedding_setup(const mjModel* m, aqWater* W);
void aq_shedding(const mjModel* m, const aqGeom* g, const mjtNum ul[3], const mjtNum wl[3],
                 mjtNum Fl[3], mjtNum Tl[3]);

#endif  // AQUAEVO_WATER_WATER_H_
