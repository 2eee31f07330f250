// aquaevo.water: a MuJoCo engine plugin (passive forces) for buoyancy and quadratic drag.
//
// Buoyancy, eq. (1) of Nakamura et al. 2009:  F_B = -rho V g, per geom, at its centre of volume.
// Drag, eq. (2):  F_D = C_D 1/2 rho U^2 S, distributed over the surface and integrated exactly over
// every box face and mesh triangle under the body's rigid velocity field (linear across a face):
//   pressure  (default): dF = -1/2 rho C_D (u.n)^2 n dA   where u.n > 0, else 0
//   projected          : dF = -1/2 rho C_D (u.n)   u dA   where u.n > 0, else 0
// u is the local velocity relative to the water (m->opt.wind).  Spheres: -1/2 rho C_D pi r^2 |u| u.
//
// The clipped region {u.n > 0} of a face is a convex polygon; every integrand is a polynomial of
// degree <= 3 in the face's 2-D coordinates, so the forces follow exactly from the polygon's
// moments M_pq = int s^p t^q dA (p + q <= 3), in closed form from its vertices.  Faces are
// handled in their geom's frame.  The NumPy twin (reference.py) computes the moments by
// Gauss-Legendre quadrature of Green's theorem along each edge, in the world frame.

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <mujoco/mujoco.h>

#include "polygon.h"
#include "vec3.h"
#include "water.h"

static const char* const aq_attributes[] = {
  "density", "cd_sphere", "cd_box", "cd_mesh", "drag", "exclude_groups", "skin_friction",
  "occlusion", "added_mass", "shedding",
};
#define AQ_NATTRIBUTE ((int)(sizeof(aq_attributes) / sizeof(aq_attributes[0])))

//---------------------------------- configuration -------------------------------------------------

static const char* aq_config_str(const mjModel* m, int instance, const char* key) {
  const char* s = mj_getPluginConfig(m, instance, key);
  if (!s) return NULL;
  while (*s == ' ' || *s == '\t') s++;
  return *s ? s : NULL;
}

static mjtNum aq_config_number(const mjModel* m, int instance, const char* key, mjtNum dflt) {
  const char* s = aq_config_str(m, instance, key);
  if (!s) return dflt;
  char* end = NULL;
  double x = strtod(s, &end);
  while (end && (*end == ' ' || *end == '\t')) end++;
  if (end == s || (end && *end) || !isfinite(x) || x < 0) {
    mju_error("%s: config key '%s' must be a finite number >= 0, got '%s'",
              AQ_PLUGIN_NAME, key, s);
  }
  return x;
}

static int aq_config_bool(const mjModel* m, int instance, const char* key) {
  const char* s = aq_config_str(m, instance, key);
  if (!s || !strcmp(s, "false")) return 0;
  if (!strcmp(s, "true")) return 1;
  mju_error("%s: config key '%s' must be 'true' or 'false', got '%s'", AQ_PLUGIN_NAME, key, s);
  return 0;
}

static void aq_read_config(const mjModel* m, int instance, aqConfig* cfg) {
  cfg->density = aq_config_number(m, instance, "density", 998.203);
  cfg->cd_sphere = aq_config_number(m, instance, "cd_sphere", 0.47);
  cfg->cd_box = aq_config_number(m, instance, "cd_box", 1.50);
  cfg->cd_mesh = aq_config_number(m, instance, "cd_mesh", 2.10);

  const char* drag = aq_config_str(m, instance, "drag");
  cfg->drag = AQ_DRAG_PRESSURE;
  if (drag && !strcmp(drag, "projected")) {
    cfg->drag = AQ_DRAG_PROJECTED;
  } else if (drag && strcmp(drag, "pressure")) {
    mju_error("%s: config key 'drag' must be 'pressure' or 'projected', got '%s'",
              AQ_PLUGIN_NAME, drag);
  }

  cfg->skin_friction = aq_config_number(m, instance, "skin_friction", 0);
  cfg->occlusion = aq_config_bool(m, instance, "occlusion");
  cfg->added_mass = aq_config_bool(m, instance, "added_mass");
  cfg->shedding = aq_config_bool(m, instance, "shedding");

  cfg->exclude_mask = 0;
  const char* s = aq_config_str(m, instance, "exclude_groups");
  while (s && *s) {
    char* end = NULL;
    long g = strtol(s, &end, 10);
    if (end == s || g < 0 || g >= 31 || (*end && *end != ' ' && *end != ',' && *end != '\t')) {
      mju_error("%s: config key 'exclude_groups' must be geom groups (integers 0-30) separated "
                "by spaces, got '%s'", AQ_PLUGIN_NAME, aq_config_str(m, instance, "exclude_groups"));
    }
    cfg->exclude_mask |= 1 << g;
    s = end;
    while (*s == ' ' || *s == ',' || *s == '\t') s++;
  }
}

static const char* aq_geom_type_name(int type) {
  switch (type) {
    case mjGEOM_PLANE: return "plane";
    case mjGEOM_HFIELD: return "hfield";
    case mjGEOM_SPHERE: return "sphere";
    case mjGEOM_CAPSULE: return "capsule";
    case mjGEOM_ELLIPSOID: return "ellipsoid";
    case mjGEOM_CYLINDER: return "cylinder";
    case mjGEOM_BOX: return "box";
    case mjGEOM_MESH: return "mesh";
    case mjGEOM_SDF: return "sdf";
    default: return "unknown";
  }
}

// 1 if geom i feels the water; refuses (mju_error) a geom of a type the water does not model
static int aq_geom_in_water(const mjModel* m, const aqConfig* cfg, int i) {
  if (m->geom_bodyid[i] == 0) return 0;  // world geoms never feel the water
  int group = m->geom_group[i];
  if (group >= 0 && group < 31 && (cfg->exclude_mask & (1 << group))) return 0;
  int type = m->geom_type[i];
  if (type == mjGEOM_SPHERE || type == mjGEOM_BOX || type == mjGEOM_MESH) return 1;
  const char* name = mj_id2name(m, mjOBJ_GEOM, i);
  const char* body = mj_id2name(m, mjOBJ_BODY, m->geom_bodyid[i]);
  mju_error("%s: geom '%s' (id %d, body '%s') is a %s, which the water does not model; it "
            "models box, sphere and mesh geoms. Change its type, or exclude its group from the "
            "water with <config key=\"exclude_groups\" value=\"%d\"/>",
            AQ_PLUGIN_NAME, name ? name : "(unnamed)", i, body ? body : "(unnamed)",
            aq_geom_type_name(type), group);
  return 0;
}

//---------------------------------- face forces ---------------------------------------------------

// Force and torque (about the face origin) of the drag on one planar face with axes e1 e2 n,
// from the moments M of the pushing region. u: relative velocity at the face origin; b1 = w x e1,
// b2 = w x e2 its rates along the face axes; f = al + be1 s + be2 t = u(s, t) . n.
static void aq_face_wrench(int drag, mjtNum k, const mjtNum M[10], const mjtNum u[3],
                           const mjtNum b1[3], const mjtNum b2[3], const mjtNum e1[3],
                           const mjtNum e2[3], const mjtNum n[3], mjtNum al, mjtNum be1,
                           mjtNum be2, mjtNum F[3], mjtNum T[3]) {
  mjtNum tmp[3], c1[3], c2[3];
  if (drag == AQ_DRAG_PRESSURE) {
    // integrals of f^2, s f^2, t f^2
    mjtNum a2 = al * al, ab1 = 2 * al * be1, ab2 = 2 * al * be2;
    mjtNum b11 = be1 * be1, b12 = 2 * be1 * be2, b22 = be2 * be2;
    mjtNum I0 = a2 * M[0] + ab1 * M[1] + ab2 * M[2] + b11 * M[3] + b12 * M[4] + b22 * M[5];
    mjtNum Is = a2 * M[1] + ab1 * M[3] + ab2 * M[4] + b11 * M[6] + b12 * M[7] + b22 * M[8];
    mjtNum It = a2 * M[2] + ab1 * M[4] + ab2 * M[5] + b11 * M[7] + b12 * M[8] + b22 * M[9];
    v_scl(F, n, -k * I0);
    v_cross(c1, e1, n);
    v_cross(c2, e2, n);
    v_scl(T, c1, -k * Is);
    v_addscl(T, c2, -k * It);
  } else {
    // integrals of f, s f, t f, s^2 f, s t f, t^2 f
    mjtNum L0 = al * M[0] + be1 * M[1] + be2 * M[2];
    mjtNum Ls = al * M[1] + be1 * M[3] + be2 * M[4];
    mjtNum Lt = al * M[2] + be1 * M[4] + be2 * M[5];
    mjtNum Lss = al * M[3] + be1 * M[6] + be2 * M[7];
    mjtNum Lst = al * M[4] + be1 * M[7] + be2 * M[8];
    mjtNum Ltt = al * M[5] + be1 * M[8] + be2 * M[9];
    v_scl(F, u, -k * L0);
    v_addscl(F, b1, -k * Ls);
    v_addscl(F, b2, -k * Lt);
    // T = -k [ e1 x (Ls u + Lss b1 + Lst b2) + e2 x (Lt u + Lst b1 + Ltt b2) ]
    v_scl(tmp, u, Ls);
    v_addscl(tmp, b1, Lss);
    v_addscl(tmp, b2, Lst);
    v_cross(c1, e1, tmp);
    v_scl(tmp, u, Lt);
    v_addscl(tmp, b1, Lst);
    v_addscl(tmp, b2, Ltt);
    v_cross(c2, e2, tmp);
    v_scl(T, c1, -k);
    v_addscl(T, c2, -k);
  }
}

// velocity relative to the water of the point p (world) of body b, world frame
static void aq_point_velocity(const mjModel* m, const mjData* d, int b, const mjtNum p[3],
                              mjtNum u[3]) {
  const mjtNum* cvel = d->cvel + 6 * b;
  const mjtNum* com = d->subtree_com + 3 * m->body_rootid[b];
  mjtNum r[3] = {p[0] - com[0], p[1] - com[1], p[2] - com[2]};
  v_cross(u, cvel, r);
  u[0] += cvel[3] - m->opt.wind[0];
  u[1] += cvel[4] - m->opt.wind[1];
  u[2] += cvel[5] - m->opt.wind[2];
}

// M less the moments of the parts of face `face` that covers take away (occlusion), each clipped
// to where al + be1 s + be2 t >= 0
static void aq_uncover(mjtNum M[10], const aqCover* cov, int ncov, int face, mjtNum al,
                       mjtNum be1, mjtNum be2) {
  for (int i = 0; i < ncov; i++) {
    if (cov[i].face != face) continue;
    mjtNum Q[AQ_COVER_MAXV + 2][2], Mc[10];
    int q = aq_clip((const mjtNum(*)[2])cov[i].P, cov[i].np, al, be1, be2, Q);
    if (q < 3) continue;
    aq_polygon_moments((const mjtNum(*)[2])Q, q, Mc);
    for (int j = 0; j < 10; j++) M[j] -= cov[i].sign * Mc[j];
  }
}

// Drag on one planar face, all in the geom frame: face origin c, axes e1 e2 n, polygon P (np
// vertices) in (e1, e2); u, w: the relative velocity at the geom centre and the angular velocity.
// Adds the force and the torque about the geom centre into F, T.
static void aq_face(int drag, mjtNum k, const mjtNum c[3], const mjtNum e1[3], const mjtNum e2[3],
                    const mjtNum n[3], const mjtNum P[][2], int np, int centered_rect,
                    const mjtNum u[3], const mjtNum w[3], const aqCover* cov, int ncov, int face,
                    mjtNum F[3], mjtNum T[3]) {
  mjtNum uf[3], b1[3], b2[3];
  v_cross(uf, w, c);
  v_add(uf, u);
  v_cross(b1, w, e1);
  v_cross(b2, w, e2);
  mjtNum al = v_dot(uf, n), be1 = v_dot(b1, n), be2 = v_dot(b2, n);

  int npos = 0, nneg = 0;
  for (int i = 0; i < np; i++) {
    mjtNum f = al + be1 * P[i][0] + be2 * P[i][1];
    npos += f > 0;
    nneg += f < 0;
  }
  if (!npos) return;

  mjtNum M[10];
  if (!nneg && centered_rect) {
    // the whole rectangle [-a, a] x [-h, h]: odd moments vanish
    mjtNum a = P[2][0], h = P[2][1], area = 4 * a * h;
    memset(M, 0, sizeof(M));
    M[0] = area;
    M[3] = area * a * a / 3;
    M[5] = area * h * h / 3;
  } else if (!nneg) {
    aq_polygon_moments(P, np, M);
  } else {
    mjtNum Q[8][2];
    aq_polygon_moments((const mjtNum(*)[2])Q, aq_clip(P, np, al, be1, be2, Q), M);
  }
  aq_uncover(M, cov, ncov, face, al, be1, be2);

  mjtNum Ff[3], Tf[3], cxF[3];
  aq_face_wrench(drag, k, M, uf, b1, b2, e1, e2, n, al, be1, be2, Ff, Tf);
  v_cross(cxF, c, Ff);
  v_add(F, Ff);
  v_add(T, Tf);
  v_add(T, cxF);
}

// The pressure reading on a box, specialised to its own frame (the default and hot path; the
// general aq_face gives the same numbers, which the tests check through the NumPy twin). Face
// (ax, sgn): n = sgn e_ax, centre c = sgn size[ax] e_ax, axes e_i1, e_i2 with (ax, i1, i2) cyclic.
// Then u.n = sgn ul[ax] - sgn w[i2] s + sgn w[i1] t, the force is along n (through c, so no c x F
// term), and the torque about c is k sgn (Is e_i2 - It e_i1).
static void aq_box_pressure(mjtNum k, const mjtNum size[3], const mjtNum ul[3],
                            const mjtNum wl[3], const aqCover* cov, int ncov, mjtNum F[3],
                            mjtNum T[3]) {
  for (int ax = 0; ax < 3; ax++) {
    const int i1 = (ax + 1) % 3, i2 = (ax + 2) % 3;
    const mjtNum a = size[i1], h = size[i2];
    const mjtNum spread = fabs(wl[i2]) * a + fabs(wl[i1]) * h;  // max |f - al| on the face
    for (int sgn = -1; sgn <= 1; sgn += 2) {
      const mjtNum al = sgn * ul[ax], be1 = -sgn * wl[i2], be2 = sgn * wl[i1];
      if (al + spread <= 0) continue;  // no point of the face moves into the water
      mjtNum M[10];
      if (al - spread >= 0) {  // the whole face pushes: odd moments of the rectangle vanish
        const mjtNum area = 4 * a * h;
        memset(M, 0, sizeof(M));
        M[0] = area;
        M[3] = area * a * a / 3;
        M[5] = area * h * h / 3;
      } else {
        const mjtNum P[4][2] = {{-a, -h}, {a, -h}, {a, h}, {-a, h}};
        mjtNum Q[8][2];
        aq_polygon_moments((const mjtNum(*)[2])Q, aq_clip(P, 4, al, be1, be2, Q), M);
      }
      if (ncov) aq_uncover(M, cov, ncov, 2 * ax + (sgn > 0), al, be1, be2);
      const mjtNum a2 = al * al, ab1 = 2 * al * be1, ab2 = 2 * al * be2;
      const mjtNum b11 = be1 * be1, b12 = 2 * be1 * be2, b22 = be2 * be2;
      const mjtNum I0 = a2 * M[0] + ab1 * M[1] + ab2 * M[2] + b11 * M[3] + b12 * M[4] + b22 * M[5];
      const mjtNum Is = a2 * M[1] + ab1 * M[3] + ab2 * M[4] + b11 * M[6] + b12 * M[7] + b22 * M[8];
      const mjtNum It = a2 * M[2] + ab1 * M[4] + ab2 * M[5] + b11 * M[7] + b12 * M[8] + b22 * M[9];
      F[ax] -= k * sgn * I0;
      T[i2] += k * sgn * Is;
      T[i1] -= k * sgn * It;
    }
  }
}

//---------------------------------- per geom ------------------------------------------------------

// the skin friction over every face of a box or mesh geom, less the covered parts (geom frame)
static void aq_geom_friction(const aqWater* W, const mjModel* m, const aqGeom* g, mjtNum kf,
                             const mjtNum ul[3], const mjtNum wl[3], mjtNum Fl[3], mjtNum Tl[3]) {
  const aqCover* cov = W->cover + g->cover_adr;
  int nface = g->type == mjGEOM_BOX ? 6 : g->tri_num;
  if (g->type == mjGEOM_BOX) {  // each face specialised to the box's frame
    const mjtNum* size = m->geom_size + 3 * g->geom;
    int ncov = W->cfg.occlusion ? g->cover_num : 0;
    for (int f = 0; f < 6; f++) aq_box_face_friction(kf, size, f, cov, ncov, ul, wl, Fl, Tl);
    return;
  }
  for (int f = 0; f < nface; f++) {
    aqFace F;
    if (!aq_face_of(W, m, g, f, &F)) continue;
    {
      aq_polygon_friction(kf, F.c, F.e1, F.e2, F.n, (const mjtNum(*)[2])F.P, F.np, 1, ul, wl,
                          Fl, Tl);
    }
    for (int i = 0; W->cfg.occlusion && i < g->cover_num; i++) {
      if (cov[i].face != f) continue;
      aq_polygon_friction(kf, F.c, F.e1, F.e2, F.n, (const mjtNum(*)[2])cov[i].P, cov[i].np,
                          -cov[i].sign, ul, wl, Fl, Tl);
    }
  }
}

// adds the geom's buoyancy, drag, skin friction and shedding into the body's force F and torque T
// about the point ref (world frame); reads d, writes nothing in it
void aq_geom_wrench(const aqWater* W, const mjModel* m, const mjData* d, const aqGeom* g,
                    const mjtNum ref[3], int gravity_on, mjtNum F[3], mjtNum T[3]) {
  const mjtNum* xpos = d->geom_xpos + 3 * g->geom;
  const mjtNum* R = d->geom_xmat + 9 * g->geom;  // row-major: column j is the geom's axis j
  const mjtNum* size = m->geom_size + 3 * g->geom;
  mjtNum r[3], tmp[3];
  mjtNum k = 0.5 * W->cfg.density * g->cd;
  mjtNum kf = g->type == mjGEOM_SPHERE ? 0 : 0.5 * W->cfg.density * W->cfg.skin_friction;

  // buoyancy at the centre of volume
  if (gravity_on && W->cfg.density > 0) {
    mjtNum cv[3], Fb[3];
    v_mat(cv, R, g->cvol);
    v_add(cv, xpos);
    v_scl(Fb, m->opt.gravity, -W->cfg.density * g->volume);
    v_sub(r, cv, ref);
    v_cross(tmp, r, Fb);
    v_add(F, Fb);
    v_add(T, tmp);
  }
  int shed = W->cfg.shedding && g->type == mjGEOM_BOX;
  if (k == 0 && kf == 0 && !shed) return;

  const aqCover* cov = W->cover + g->cover_adr;
  int ncov = W->cfg.occlusion ? g->cover_num : 0;  // (shedding finds them without occlusion)
  mjtNum u[3], Fg[3] = {0, 0, 0};
  aq_point_velocity(m, d, g->body, xpos, u);
  if (g->type == mjGEOM_SPHERE) {
    v_scl(Fg, u, -k * mjPI * size[0] * size[0] * v_norm(u));
  } else {
    // faces in the geom frame: rotate the velocities in once, the wrench out once
    mjtNum ul[3], wl[3], Fl[3] = {0, 0, 0}, Tl[3] = {0, 0, 0}, Tg[3];
    v_matT(ul, R, u);
    v_matT(wl, R, d->cvel + 6 * g->body);
    if (k == 0) {
      // skin friction alone
    } else if (g->type == mjGEOM_BOX && W->cfg.drag == AQ_DRAG_PRESSURE) {
      aq_box_pressure(k, size, ul, wl, cov, ncov, Fl, Tl);
    } else if (g->type == mjGEOM_BOX) {
      static const mjtNum axis[3][3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
      for (int ax = 0; ax < 3; ax++) {
        int i1 = (ax + 1) % 3, i2 = (ax + 2) % 3;
        mjtNum a = size[i1], h = size[i2];
        mjtNum P[4][2] = {{-a, -h}, {a, -h}, {a, h}, {-a, h}};
        for (int sgn = -1; sgn <= 1; sgn += 2) {
          mjtNum n[3] = {0, 0, 0}, c[3] = {0, 0, 0};
          n[ax] = sgn;
          c[ax] = sgn * size[ax];
          aq_face(W->cfg.drag, k, c, axis[i1], axis[i2], n, (const mjtNum(*)[2])P, 4, 1, ul, wl,
                  cov, ncov, 2 * ax + (sgn > 0), Fl, Tl);
        }
      }
    } else {
      for (int j = 0; j < g->tri_num; j++) {
        const aqTri* t = W->tri + g->tri_adr + j;
        mjtNum P[3][2] = {{0, 0}, {t->p1x, 0}, {t->p2x, t->p2y}};
        aq_face(W->cfg.drag, k, t->v0, t->e1, t->e2, t->n, (const mjtNum(*)[2])P, 3, 0, ul, wl,
                cov, ncov, j, Fl, Tl);
      }
    }
    if (kf > 0) aq_geom_friction(W, m, g, kf, ul, wl, Fl, Tl);
    if (shed) aq_shedding(m, g, ul, wl, Fl, Tl);
    v_mat(Fg, R, Fl);
    v_mat(Tg, R, Tl);
    v_add(T, Tg);
  }
  v_sub(r, xpos, ref);
  v_cross(tmp, r, Fg);
  v_add(F, Fg);
  v_add(T, tmp);
}

//---------------------------------- meshes --------------------------------------------------------

// volume and centre of volume of a closed triangle mesh (divergence theorem); fills its triangle
// frames, oriented outward
static void aq_mesh_setup(const mjModel* m, int mesh, aqGeom* g, aqTri* tri) {
  const float* vert = m->mesh_vert + 3 * m->mesh_vertadr[mesh];
  const int* face = m->mesh_face + 3 * m->mesh_faceadr[mesh];
  int nface = m->mesh_facenum[mesh];
  mjtNum vol = 0, cen[3] = {0, 0, 0};
  for (int f = 0; f < nface; f++) {
    mjtNum p[3][3];
    for (int i = 0; i < 3; i++)
      for (int j = 0; j < 3; j++) p[i][j] = vert[3 * face[3 * f + i] + j];
    mjtNum cr[3];
    v_cross(cr, p[1], p[2]);
    mjtNum v6 = v_dot(p[0], cr);  // 6 x signed volume of the tetrahedron (0, p0, p1, p2)
    vol += v6 / 6;
    for (int j = 0; j < 3; j++) cen[j] += v6 / 24 * (p[0][j] + p[1][j] + p[2][j]);
  }
  int flip = vol < 0;
  if (vol != 0) v_scl(cen, cen, 1 / vol);
  g->volume = fabs(vol);
  v_copy(g->cvol, cen);

  for (int f = 0; f < nface; f++) {
    mjtNum p[3][3], d1[3], d2[3];
    int order[3] = {0, flip ? 2 : 1, flip ? 1 : 2};
    for (int i = 0; i < 3; i++)
      for (int j = 0; j < 3; j++) p[i][j] = vert[3 * face[3 * f + order[i]] + j];
    aqTri* t = tri + f;
    v_copy(t->v0, p[0]);
    v_sub(d1, p[1], p[0]);
    v_sub(d2, p[2], p[0]);
    mjtNum len = v_norm(d1);
    v_cross(t->n, d1, d2);
    mjtNum nn = v_norm(t->n);
    if (len == 0 || nn == 0) {  // degenerate triangle: zero area, no force
      memset(t, 0, sizeof(*t));
      continue;
    }
    v_scl(t->n, t->n, 1 / nn);
    v_scl(t->e1, d1, 1 / len);
    v_cross(t->e2, t->n, t->e1);
    t->p1x = len;
    t->p2x = v_dot(d2, t->e1);
    t->p2y = v_dot(d2, t->e2);
  }
}

//---------------------------------- plugin callbacks ----------------------------------------------

static int aq_nstate(const mjModel* m, int instance) {
  // runs while the model is compiled: refuse bad config and unsupported geoms here, so that the
  // error names the problem at compile time rather than at mj_makeData
  aqConfig cfg;
  aq_read_config(m, instance, &cfg);
  for (int i = 0; i < m->ngeom; i++) aq_geom_in_water(m, &cfg, i);
  if (cfg.added_mass) aq_added_mass_refuse_model(m);
  return 0;
}

static void aq_free(aqWater* W) {
  if (!W) return;
  free(W->geom);
  free(W->tri);
  free(W->cover);
  free(W->scratch);
  free(W->M_after);
  free(W);
}

static int aq_init(const mjModel* m, mjData* d, int instance) {
  aqConfig cfg;
  aq_read_config(m, instance, &cfg);
  if (cfg.added_mass) {
    // refused before anything is allocated (mju_error does not return); the simple flags are
    // set after the plugins' nstate, so here, at mj_makeData
    aq_added_mass_refuse_model(m);
    for (int i = 0; i < m->ngeom; i++) {
      if (aq_geom_in_water(m, &cfg, i)) aq_added_mass_refuse_simple(m, m->geom_bodyid[i]);
    }
  }
  aqWater* W = (aqWater*)calloc(1, sizeof(aqWater));
  if (!W) return -1;
  W->cfg = cfg;
  int ntri = 0;
  for (int i = 0; i < m->ngeom; i++) {
    if (!aq_geom_in_water(m, &W->cfg, i)) continue;
    W->ngeom++;
    if (m->geom_type[i] == mjGEOM_MESH) ntri += m->mesh_facenum[m->geom_dataid[i]];
  }
  W->geom = (aqGeom*)calloc(W->ngeom ? W->ngeom : 1, sizeof(aqGeom));
  W->tri = (aqTri*)calloc(ntri ? ntri : 1, sizeof(aqTri));
  if (!W->geom || !W->tri) {
    aq_free(W);
    return -1;
  }
  int ng = 0;
  for (int i = 0; i < m->ngeom; i++) {
    if (!aq_geom_in_water(m, &W->cfg, i)) continue;
    aqGeom* g = W->geom + ng++;
    const mjtNum* s = m->geom_size + 3 * i;
    g->geom = i;
    g->body = m->geom_bodyid[i];
    g->type = m->geom_type[i];
    if (g->type == mjGEOM_SPHERE) {
      g->cd = W->cfg.cd_sphere;
      g->volume = 4.0 / 3.0 * mjPI * s[0] * s[0] * s[0];
    } else if (g->type == mjGEOM_BOX) {
      g->cd = W->cfg.cd_box;
      g->volume = 8 * s[0] * s[1] * s[2];
    } else {
      int mesh = m->geom_dataid[i];
      g->cd = W->cfg.cd_mesh;
      g->tri_adr = W->ntri;
      g->tri_num = m->mesh_facenum[mesh];
      aq_mesh_setup(m, mesh, g, W->tri + W->ntri);
      W->ntri += g->tri_num;
    }
  }
  if (W->cfg.added_mass) {
    for (int i = 0; i < W->ngeom; i++) aq_added_mass_geom(m, W->geom + i, W->cfg.density);
    W->scratch = (mjtNum*)calloc(24 * m->nv + 2 * m->nv * m->nv + 1, sizeof(mjtNum));
    W->M_after = (mjtNum*)calloc(m->nC + 1, sizeof(mjtNum));
  }
  if (((W->cfg.occlusion || W->cfg.shedding) && aq_find_covers(m, W)) ||
      (W->cfg.added_mass && (!W->scratch || !W->M_after))) {
    aq_free(W);
    return -1;
  }
  if (W->cfg.shedding) aq_shedding_setup(m, W);
  d->plugin_data[instance] = (uintptr_t)W;
  return 0;
}

static void aq_destroy(mjData* d, int instance) {
  aq_free((aqWater*)d->plugin_data[instance]);
  d->plugin_data[instance] = 0;
}

static void aq_copy(mjData* dest, const mjModel* m, const mjData* src, int instance) {
  aq_destroy(dest, instance);
  if (aq_init(m, dest, instance)) {  // all of its data derives from the model...
    mju_error("%s: out of memory while copying mjData", AQ_PLUGIN_NAME);
  }
  // ... but what the copied d->M already holds: its added mass, not to be added again
  const aqWater* from = (const aqWater*)src->plugin_data[instance];
  aqWater* to = (aqWater*)dest->plugin_data[instance];
  if (from && to && from->M_after && to->M_after) {
    memcpy(to->M_after, from->M_after, m->nC * sizeof(mjtNum));
    to->M_after_valid = from->M_after_valid;
  }
}

static void aq_reset(const mjModel* m, mjtNum* plugin_state, void* plugin_data, int instance) {
  (void)m;
  (void)plugin_state;
  (void)plugin_data;
  (void)instance;
}

static void aq_compute(const mjModel* m, mjData* d, int instance, int capability_bit) {
  (void)capability_bit;
  const aqWater* W = (const aqWater*)d->plugin_data[instance];
  if (!W) return;
  int gravity_on = !(m->opt.disableflags & mjDSBL_GRAVITY);
  int i = 0;
  while (i < W->ngeom) {
    int b = W->geom[i].body;
    const mjtNum* ref = d->xipos + 3 * b;
    mjtNum F[3] = {0, 0, 0}, T[3] = {0, 0, 0};
    for (; i < W->ngeom && W->geom[i].body == b; i++) {
      aq_geom_wrench(W, m, d, W->geom + i, ref, gravity_on, F, T);
    }
    mj_applyFT(m, d, F, T, ref, b, d->qfrc_passive);
  }
  if (W->cfg.added_mass) aq_added_mass(m, d, (aqWater*)W);
}

mjPLUGIN_LIB_INIT(aquaevo_water) {
  mjpPlugin plugin;
  mjp_defaultPlugin(&plugin);
  plugin.name = AQ_PLUGIN_NAME;
  plugin.capabilityflags = mjPLUGIN_PASSIVE;
  plugin.nattribute = AQ_NATTRIBUTE;
  plugin.attributes = aq_attributes;
  plugin.nstate = aq_nstate;
  plugin.init = aq_init;
  plugin.destroy = aq_destroy;
  plugin.copy = aq_copy;
  plugin.reset = aq_reset;
  plugin.compute = aq_compute;
  mjp_registerPlugin(&plugin);
}
