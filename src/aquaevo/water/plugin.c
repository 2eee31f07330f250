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
// moments M_pq = int s^p t^q dA (p + q <= 3), computed with a 7-point triangle rule exact for
// cubics.  The NumPy twin (reference.py) computes the same moments by Green's theorem instead.

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <mujoco/mujoco.h>

#define AQ_PLUGIN_NAME "aquaevo.water"

enum { AQ_DRAG_PRESSURE = 0, AQ_DRAG_PROJECTED = 1 };

static const char* const aq_attributes[] = {
  "density", "cd_sphere", "cd_box", "cd_mesh", "drag", "exclude_groups",
};
#define AQ_NATTRIBUTE ((int)(sizeof(aq_attributes) / sizeof(aq_attributes[0])))

typedef struct {
  mjtNum density;       // kg/m^3
  mjtNum cd_sphere;     // drag coefficients, dimensionless
  mjtNum cd_box;
  mjtNum cd_mesh;
  int drag;             // AQ_DRAG_*
  int exclude_mask;     // bit g set: geoms of group g feel no water
} aqConfig;

typedef struct {
  mjtNum v0[3], e1[3], e2[3], n[3];  // triangle frame in the geom frame (n outward)
  mjtNum p1x, p2x, p2y;              // 2-D vertices (0,0), (p1x,0), (p2x,p2y) in (e1,e2)
} aqTri;

typedef struct {
  int geom;
  int body;
  int type;             // mjGEOM_SPHERE, mjGEOM_BOX or mjGEOM_MESH
  mjtNum cd;
  mjtNum volume;        // m^3
  mjtNum cvol[3];       // centre of volume in the geom frame
  int tri_adr, tri_num; // mesh triangles in aqWater.tri
} aqGeom;

typedef struct {
  aqConfig cfg;
  int ngeom;
  aqGeom* geom;
  int ntri;
  aqTri* tri;
} aqWater;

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

//---------------------------------- polygon moments -----------------------------------------------

// moments of a triangle, added into M (order 00 10 01 20 11 02 30 21 12 03); exact for cubics:
// vertices weight 1/20, edge midpoints 2/15, centroid 9/20
static void aq_tri_moments(const mjtNum a[2], const mjtNum b[2], const mjtNum c[2], mjtNum M[10]) {
  mjtNum area = 0.5 * fabs((b[0] - a[0]) * (c[1] - a[1]) - (c[0] - a[0]) * (b[1] - a[1]));
  if (area == 0) return;
  mjtNum px[7] = {a[0], b[0], c[0], 0.5 * (a[0] + b[0]), 0.5 * (b[0] + c[0]), 0.5 * (c[0] + a[0]),
                  (a[0] + b[0] + c[0]) / 3};
  mjtNum py[7] = {a[1], b[1], c[1], 0.5 * (a[1] + b[1]), 0.5 * (b[1] + c[1]), 0.5 * (c[1] + a[1]),
                  (a[1] + b[1] + c[1]) / 3};
  static const mjtNum w[7] = {1.0 / 20, 1.0 / 20, 1.0 / 20, 2.0 / 15, 2.0 / 15, 2.0 / 15, 9.0 / 20};
  for (int k = 0; k < 7; k++) {
    mjtNum s = px[k], t = py[k], wa = w[k] * area;
    M[0] += wa;
    M[1] += wa * s;
    M[2] += wa * t;
    M[3] += wa * s * s;
    M[4] += wa * s * t;
    M[5] += wa * t * t;
    M[6] += wa * s * s * s;
    M[7] += wa * s * s * t;
    M[8] += wa * s * t * t;
    M[9] += wa * t * t * t;
  }
}

// moments of the part of convex polygon P (n <= 4 vertices) where f = al + b1 s + b2 t > 0
static void aq_clipped_moments(const mjtNum P[][2], int n, mjtNum al, mjtNum b1, mjtNum b2,
                               mjtNum M[10]) {
  mjtNum Q[8][2];
  int q = 0;
  for (int i = 0; i < n; i++) {
    const mjtNum* p = P[i];
    const mjtNum* r = P[(i + 1) % n];
    mjtNum fp = al + b1 * p[0] + b2 * p[1];
    mjtNum fr = al + b1 * r[0] + b2 * r[1];
    if (fp >= 0) {
      Q[q][0] = p[0];
      Q[q][1] = p[1];
      q++;
    }
    if ((fp > 0 && fr < 0) || (fp < 0 && fr > 0)) {
      mjtNum lam = fp / (fp - fr);
      Q[q][0] = p[0] + lam * (r[0] - p[0]);
      Q[q][1] = p[1] + lam * (r[1] - p[1]);
      q++;
    }
  }
  for (int i = 1; i + 1 < q; i++) aq_tri_moments(Q[0], Q[i], Q[i + 1], M);
}

//---------------------------------- face forces ---------------------------------------------------

// Force and torque (about the face origin c) of the drag on one planar face.
// u: velocity of the water relative... (body velocity minus wind) at c; b1 = w x e1, b2 = w x e2
// are its rates of change along the face axes.  Adds into F, T.
static void aq_face_wrench(int drag, mjtNum k, const mjtNum M[10], const mjtNum u[3],
                           const mjtNum b1[3], const mjtNum b2[3], const mjtNum e1[3],
                           const mjtNum e2[3], const mjtNum n[3], mjtNum al, mjtNum be1,
                           mjtNum be2, mjtNum F[3], mjtNum T[3]) {
  mjtNum tmp[3], c1[3], c2[3];
  if (drag == AQ_DRAG_PRESSURE) {
    // integrals of f^2, s f^2, t f^2 with f = al + be1 s + be2 t
    mjtNum a2 = al * al, ab1 = 2 * al * be1, ab2 = 2 * al * be2;
    mjtNum b11 = be1 * be1, b12 = 2 * be1 * be2, b22 = be2 * be2;
    mjtNum I0 = a2 * M[0] + ab1 * M[1] + ab2 * M[2] + b11 * M[3] + b12 * M[4] + b22 * M[5];
    mjtNum Is = a2 * M[1] + ab1 * M[3] + ab2 * M[4] + b11 * M[6] + b12 * M[7] + b22 * M[8];
    mjtNum It = a2 * M[2] + ab1 * M[4] + ab2 * M[5] + b11 * M[7] + b12 * M[8] + b22 * M[9];
    mju_addToScl3(F, n, -k * I0);
    mju_cross(c1, e1, n);
    mju_cross(c2, e2, n);
    mju_addToScl3(T, c1, -k * Is);
    mju_addToScl3(T, c2, -k * It);
  } else {
    // integrals of f, s f, t f, s^2 f, s t f, t^2 f
    mjtNum L0 = al * M[0] + be1 * M[1] + be2 * M[2];
    mjtNum Ls = al * M[1] + be1 * M[3] + be2 * M[4];
    mjtNum Lt = al * M[2] + be1 * M[4] + be2 * M[5];
    mjtNum Lss = al * M[3] + be1 * M[6] + be2 * M[7];
    mjtNum Lst = al * M[4] + be1 * M[7] + be2 * M[8];
    mjtNum Ltt = al * M[5] + be1 * M[8] + be2 * M[9];
    mju_addToScl3(F, u, -k * L0);
    mju_addToScl3(F, b1, -k * Ls);
    mju_addToScl3(F, b2, -k * Lt);
    // T = -k [ e1 x (Ls u + Lss b1 + Lst b2) + e2 x (Lt u + Lst b1 + Ltt b2) ]
    mju_scl3(tmp, u, Ls);
    mju_addToScl3(tmp, b1, Lss);
    mju_addToScl3(tmp, b2, Lst);
    mju_cross(c1, e1, tmp);
    mju_scl3(tmp, u, Lt);
    mju_addToScl3(tmp, b1, Lst);
    mju_addToScl3(tmp, b2, Ltt);
    mju_cross(c2, e2, tmp);
    mju_addToScl3(T, c1, -k);
    mju_addToScl3(T, c2, -k);
  }
}

// velocity relative to the water of the point p of body b
static void aq_point_velocity(const mjModel* m, const mjData* d, int b, const mjtNum p[3],
                              mjtNum u[3]) {
  const mjtNum* cvel = d->cvel + 6 * b;
  const mjtNum* com = d->subtree_com + 3 * m->body_rootid[b];
  mjtNum r[3] = {p[0] - com[0], p[1] - com[1], p[2] - com[2]};
  mju_cross(u, cvel, r);
  u[0] += cvel[3] - m->opt.wind[0];
  u[1] += cvel[4] - m->opt.wind[1];
  u[2] += cvel[5] - m->opt.wind[2];
}

// drag on the face (origin c, axes e1 e2 n, polygon P in those axes) of a body with angular
// velocity w; torque taken about the point ref
static void aq_face(const aqWater* W, const mjModel* m, const mjData* d, int b, mjtNum k,
                    const mjtNum c[3], const mjtNum e1[3], const mjtNum e2[3], const mjtNum n[3],
                    const mjtNum P[][2], int np, int is_centered_rect, const mjtNum ref[3],
                    mjtNum F[3], mjtNum T[3]) {
  mjtNum u[3], b1[3], b2[3];
  const mjtNum* w = d->cvel + 6 * b;
  aq_point_velocity(m, d, b, c, u);
  mju_cross(b1, w, e1);
  mju_cross(b2, w, e2);
  mjtNum al = mju_dot3(u, n), be1 = mju_dot3(b1, n), be2 = mju_dot3(b2, n);

  int npos = 0, nneg = 0;
  for (int i = 0; i < np; i++) {
    mjtNum f = al + be1 * P[i][0] + be2 * P[i][1];
    npos += f > 0;
    nneg += f < 0;
  }
  if (!npos) return;

  mjtNum M[10] = {0};
  if (!nneg && is_centered_rect) {
    // whole rectangle [-a, a] x [-h, h]: odd moments vanish
    mjtNum a = P[2][0], h = P[2][1], area = 4 * a * h;
    M[0] = area;
    M[3] = area * a * a / 3;
    M[5] = area * h * h / 3;
  } else if (!nneg) {
    for (int i = 1; i + 1 < np; i++) aq_tri_moments(P[0], P[i], P[i + 1], M);
  } else {
    aq_clipped_moments(P, np, al, be1, be2, M);
  }

  mjtNum Ff[3] = {0}, Tf[3] = {0}, r[3], rxF[3];
  aq_face_wrench(W->cfg.drag, k, M, u, b1, b2, e1, e2, n, al, be1, be2, Ff, Tf);
  mju_sub3(r, c, ref);
  mju_cross(rxF, r, Ff);
  mju_addTo3(F, Ff);
  mju_addTo3(T, Tf);
  mju_addTo3(T, rxF);
}

//---------------------------------- per geom ------------------------------------------------------

static void aq_geom_wrench(const aqWater* W, const mjModel* m, const mjData* d, const aqGeom* g,
                           const mjtNum ref[3], int gravity_on, mjtNum F[3], mjtNum T[3]) {
  const mjtNum* xpos = d->geom_xpos + 3 * g->geom;
  const mjtNum* R = d->geom_xmat + 9 * g->geom;  // row-major: column j is the geom's axis j
  const mjtNum* size = m->geom_size + 3 * g->geom;
  mjtNum r[3], tmp[3];
  mjtNum k = 0.5 * W->cfg.density * g->cd;

  // buoyancy at the centre of volume
  if (gravity_on && W->cfg.density > 0) {
    mjtNum cv[3], Fb[3];
    mju_mulMatVec3(cv, R, g->cvol);
    mju_addTo3(cv, xpos);
    mju_scl3(Fb, m->opt.gravity, -W->cfg.density * g->volume);
    mju_sub3(r, cv, ref);
    mju_cross(tmp, r, Fb);
    mju_addTo3(F, Fb);
    mju_addTo3(T, tmp);
  }
  if (k == 0) return;

  if (g->type == mjGEOM_SPHERE) {
    mjtNum u[3], Fd[3];
    aq_point_velocity(m, d, g->body, xpos, u);
    mju_scl3(Fd, u, -k * mjPI * size[0] * size[0] * mju_norm3(u));
    mju_sub3(r, xpos, ref);
    mju_cross(tmp, r, Fd);
    mju_addTo3(F, Fd);
    mju_addTo3(T, tmp);
  } else if (g->type == mjGEOM_BOX) {
    for (int ax = 0; ax < 3; ax++) {
      int i1 = (ax + 1) % 3, i2 = (ax + 2) % 3;
      mjtNum e1[3] = {R[i1], R[3 + i1], R[6 + i1]};
      mjtNum e2[3] = {R[i2], R[3 + i2], R[6 + i2]};
      mjtNum a = size[i1], h = size[i2];
      mjtNum P[4][2] = {{-a, -h}, {a, -h}, {a, h}, {-a, h}};
      for (int sgn = -1; sgn <= 1; sgn += 2) {
        mjtNum n[3] = {sgn * R[ax], sgn * R[3 + ax], sgn * R[6 + ax]};
        mjtNum c[3];
        mju_addScl3(c, xpos, n, size[ax]);
        aq_face(W, m, d, g->body, k, c, e1, e2, n, (const mjtNum(*)[2])P, 4, 1, ref, F, T);
      }
    }
  } else {
    for (int j = 0; j < g->tri_num; j++) {
      const aqTri* t = W->tri + g->tri_adr + j;
      mjtNum c[3], e1[3], e2[3], n[3];
      mju_mulMatVec3(c, R, t->v0);
      mju_addTo3(c, xpos);
      mju_mulMatVec3(e1, R, t->e1);
      mju_mulMatVec3(e2, R, t->e2);
      mju_mulMatVec3(n, R, t->n);
      mjtNum P[3][2] = {{0, 0}, {t->p1x, 0}, {t->p2x, t->p2y}};
      aq_face(W, m, d, g->body, k, c, e1, e2, n, (const mjtNum(*)[2])P, 3, 0, ref, F, T);
    }
  }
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
    mju_cross(cr, p[1], p[2]);
    mjtNum v6 = mju_dot3(p[0], cr);  // 6 x signed volume of the tetrahedron (0, p0, p1, p2)
    vol += v6 / 6;
    for (int j = 0; j < 3; j++) cen[j] += v6 / 24 * (p[0][j] + p[1][j] + p[2][j]);
  }
  int flip = vol < 0;
  if (vol != 0) mju_scl3(cen, cen, 1 / vol);
  g->volume = fabs(vol);
  mju_copy3(g->cvol, cen);

  for (int f = 0; f < nface; f++) {
    mjtNum p[3][3], d1[3], d2[3];
    int order[3] = {0, flip ? 2 : 1, flip ? 1 : 2};
    for (int i = 0; i < 3; i++)
      for (int j = 0; j < 3; j++) p[i][j] = vert[3 * face[3 * f + order[i]] + j];
    aqTri* t = tri + f;
    mju_copy3(t->v0, p[0]);
    mju_sub3(d1, p[1], p[0]);
    mju_sub3(d2, p[2], p[0]);
    mjtNum len = mju_norm3(d1);
    mju_cross(t->n, d1, d2);
    mjtNum nn = mju_norm3(t->n);
    if (len == 0 || nn == 0) {  // degenerate triangle: zero area, no force
      memset(t, 0, sizeof(*t));
      continue;
    }
    mju_scl3(t->n, t->n, 1 / nn);
    mju_scl3(t->e1, d1, 1 / len);
    mju_cross(t->e2, t->n, t->e1);
    t->p1x = len;
    t->p2x = mju_dot3(d2, t->e1);
    t->p2y = mju_dot3(d2, t->e2);
  }
}

//---------------------------------- plugin callbacks ----------------------------------------------

static int aq_nstate(const mjModel* m, int instance) {
  // runs while the model is compiled: refuse bad config and unsupported geoms here, so that the
  // error names the problem at compile time rather than at mj_makeData
  aqConfig cfg;
  aq_read_config(m, instance, &cfg);
  for (int i = 0; i < m->ngeom; i++) aq_geom_in_water(m, &cfg, i);
  return 0;
}

static int aq_init(const mjModel* m, mjData* d, int instance) {
  aqWater* W = (aqWater*)calloc(1, sizeof(aqWater));
  if (!W) return -1;
  aq_read_config(m, instance, &W->cfg);
  int ntri = 0;
  for (int i = 0; i < m->ngeom; i++) {
    if (!aq_geom_in_water(m, &W->cfg, i)) continue;
    W->ngeom++;
    if (m->geom_type[i] == mjGEOM_MESH) ntri += m->mesh_facenum[m->geom_dataid[i]];
  }
  W->geom = (aqGeom*)calloc(W->ngeom ? W->ngeom : 1, sizeof(aqGeom));
  W->tri = (aqTri*)calloc(ntri ? ntri : 1, sizeof(aqTri));
  if (!W->geom || !W->tri) {
    free(W->geom);
    free(W->tri);
    free(W);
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
  d->plugin_data[instance] = (uintptr_t)W;
  return 0;
}

static void aq_destroy(mjData* d, int instance) {
  aqWater* W = (aqWater*)d->plugin_data[instance];
  if (W) {
    free(W->geom);
    free(W->tri);
    free(W);
  }
  d->plugin_data[instance] = 0;
}

static void aq_copy(mjData* dest, const mjModel* m, const mjData* src, int instance) {
  (void)src;
  aq_destroy(dest, instance);
  aq_init(m, dest, instance);  // all of its data derives from the model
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
