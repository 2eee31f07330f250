// Occlusion (config key occlusion = true): the parts of faces that other geoms of the same
// kinematic tree cover feel no water.
//
// Decided once, at init, from the model's rest pose (qpos0: every joint at its reference, the
// bodies' frames as the model gives them), in each face's own 2-D coordinates, so that it costs
// nothing per step beyond the covered polygons' moments. A point of a face is covered when the
// point 2 COVER_GAP outside it lies inside a box geom of the same tree that the water models
// (within COVER_GAP: two faces side by side in one plane do not cover each other), i.e. where two boxes touch face to face or overlap: a segment's front face
// behind the one ahead of it, the faces at a joint, a head's two halves. The covered part of a
// face is the face clipped by the six half-planes of the covering box: a convex polygon. Where two
// covers of one face overlap, their intersection is added back (inclusion-exclusion over pairs;
// three covers overlapping on one face are not corrected). Spheres and meshes cover nothing
// (their cross-sections are not polygons); a mesh's triangles are covered by boxes like a box's
// faces. As the body bends the covers stay where they were at rest (what that misses:
// docs/explanation/water.md, "Occlusion").

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include <mujoco/mujoco.h>

#include "polygon.h"
#include "vec3.h"
#include "water.h"

#define COVER_GAP 1e-6  // m
#define MIN_AREA 1e-12  // m^2: a smaller covered part is ignored

// the rest pose of every body in its tree root's frame: pos (nbody, 3), mat (nbody, 9) row-major
static void aq_rest_poses(const mjModel* m, mjtNum* pos, mjtNum* mat) {
  for (int b = 0; b < m->nbody; b++) {
    mjtNum* p = pos + 3 * b;
    mjtNum* R = mat + 9 * b;
    if (b == 0 || m->body_rootid[b] == b) {
      memset(p, 0, 3 * sizeof(mjtNum));
      memset(R, 0, 9 * sizeof(mjtNum));
      R[0] = R[4] = R[8] = 1;
      continue;
    }
    int parent = m->body_parentid[b];  // parents come first in MuJoCo's body order
    mjtNum local[9];
    mju_quat2Mat(local, m->body_quat + 4 * b);
    v_mat(p, mat + 9 * parent, m->body_pos + 3 * b);
    v_add(p, pos + 3 * parent);
    mju_mulMatMat(R, mat + 9 * parent, local, 3, 3, 3);
  }
}

// geom g's rest pose in its tree root's frame
static void aq_geom_rest(const mjModel* m, const mjtNum* bpos, const mjtNum* bmat, int g,
                         mjtNum p[3], mjtNum R[9]) {
  int b = m->geom_bodyid[g];
  mjtNum local[9];
  mju_quat2Mat(local, m->geom_quat + 4 * g);
  v_mat(p, bmat + 9 * b, m->geom_pos + 3 * g);
  v_add(p, bpos + 3 * b);
  mju_mulMatMat(R, bmat + 9 * b, local, 3, 3, 3);
}

// the part of polygon P (np vertices) where al + b1 s + b2 t >= 0, into P itself; its size
static int aq_clip_in_place(mjtNum P[][2], int np, mjtNum al, mjtNum b1, mjtNum b2) {
  mjtNum Q[AQ_COVER_MAXV + 2][2];
  if (np > AQ_COVER_MAXV - 2) return np;  // (cannot happen for the polygons clipped here)
  int q = aq_clip((const mjtNum(*)[2])P, np, al, b1, b2, Q);
  memcpy(P, Q, sizeof(mjtNum) * 2 * q);
  return q;
}

int aq_face_of(const aqWater* W, const mjModel* m, const aqGeom* g, int f, aqFace* out) {
  memset(out, 0, sizeof(*out));
  if (g->type == mjGEOM_BOX) {
    const mjtNum* size = m->geom_size + 3 * g->geom;
    int ax = f / 2, sgn = f % 2 ? 1 : -1, i1 = (ax + 1) % 3, i2 = (ax + 2) % 3;
    mjtNum a = size[i1], h = size[i2];
    out->c[ax] = sgn * size[ax];
    out->n[ax] = sgn;
    out->e1[i1] = 1;
    out->e2[i2] = 1;
    mjtNum P[4][2] = {{-a, -h}, {a, -h}, {a, h}, {-a, h}};
    memcpy(out->P, P, sizeof(P));
    out->np = 4;
    return 1;
  }
  const aqTri* t = W->tri + g->tri_adr + f;
  if (t->p1x == 0) return 0;  // degenerate triangle
  v_copy(out->c, t->v0);
  v_copy(out->e1, t->e1);
  v_copy(out->e2, t->e2);
  v_copy(out->n, t->n);
  mjtNum P[3][2] = {{0, 0}, {t->p1x, 0}, {t->p2x, t->p2y}};
  memcpy(out->P, P, sizeof(P));
  out->np = 3;
  return 1;
}

// the part of face F (of a geom at pA, RA) inside box B (at pB, RB, half sizes sB), into C
static int aq_cover_by_box(const aqFace* F, const mjtNum pA[3], const mjtNum RA[9],
                           const mjtNum pB[3], const mjtNum RB[9], const mjtNum sB[3],
                           mjtNum C[][2]) {
  // x_B(s, t) = RB^T (pA + RA (c + gap n + s e1 + t e2) - pB)
  mjtNum x0[3], d1[3], d2[3], w[3], tmp[3];
  v_copy(tmp, F->c);
  v_addscl(tmp, F->n, 2 * COVER_GAP);
  v_mat(w, RA, tmp);
  v_add(w, pA);
  v_sub(w, w, pB);
  v_matT(x0, RB, w);
  v_mat(w, RA, F->e1);
  v_matT(d1, RB, w);
  v_mat(w, RA, F->e2);
  v_matT(d2, RB, w);
  memcpy(C, F->P, sizeof(mjtNum) * 2 * F->np);
  int q = F->np;
  for (int i = 0; i < 3 && q; i++) {
    mjtNum lim = sB[i] + COVER_GAP;
    q = aq_clip_in_place(C, q, lim - x0[i], -d1[i], -d2[i]);  // x_B,i <= lim
    if (q) q = aq_clip_in_place(C, q, lim + x0[i], d1[i], d2[i]);  // x_B,i >= -lim
  }
  return q;
}

// the intersection of convex polygons A and B, into C
static int aq_intersect(const mjtNum A[][2], int na, const mjtNum B[][2], int nb, mjtNum C[][2]) {
  mjtNum area2 = 0;  // twice B's signed area: its winding
  for (int i = 0; i < nb; i++) {
    area2 += B[i][0] * B[(i + 1) % nb][1] - B[(i + 1) % nb][0] * B[i][1];
  }
  mjtNum wind = area2 < 0 ? -1 : 1;
  memcpy(C, A, sizeof(mjtNum) * 2 * na);
  int q = na;
  for (int i = 0; i < nb && q; i++) {
    const mjtNum* p = B[i];
    const mjtNum* r = B[(i + 1) % nb];
    // inside: on the left of p -> r for a counter-clockwise B
    mjtNum b1 = -wind * (r[1] - p[1]), b2 = wind * (r[0] - p[0]);
    q = aq_clip_in_place(C, q, -(b1 * p[0] + b2 * p[1]), b1, b2);
  }
  return q;
}

static mjtNum aq_area(const mjtNum P[][2], int np) {
  mjtNum M[10];
  if (np < 3) return 0;
  aq_polygon_moments(P, np, M);
  return M[0];
}

static int aq_push_cover(aqWater* W, int* cap, int face, int sign, const mjtNum P[][2], int np) {
  if (W->ncover == *cap) {
    int grown = *cap ? 2 * *cap : 16;
    aqCover* c = (aqCover*)realloc(W->cover, grown * sizeof(aqCover));
    if (!c) return -1;
    W->cover = c;
    *cap = grown;
  }
  aqCover* c = W->cover + W->ncover++;
  c->face = face;
  c->sign = sign;
  c->np = np;
  memcpy(c->P, P, sizeof(mjtNum) * 2 * np);
  return 0;
}

int aq_find_covers(const mjModel* m, aqWater* W) {
  mjtNum* bpos = (mjtNum*)malloc(sizeof(mjtNum) * 3 * m->nbody);
  mjtNum* bmat = (mjtNum*)malloc(sizeof(mjtNum) * 9 * m->nbody);
  mjtNum* gpos = (mjtNum*)malloc(sizeof(mjtNum) * 3 * (W->ngeom ? W->ngeom : 1));
  mjtNum* gmat = (mjtNum*)malloc(sizeof(mjtNum) * 9 * (W->ngeom ? W->ngeom : 1));
  int cap = 0, status = 0;
  if (!bpos || !bmat || !gpos || !gmat) {
    status = -1;
    goto done;
  }
  aq_rest_poses(m, bpos, bmat);
  for (int i = 0; i < W->ngeom; i++) {
    aq_geom_rest(m, bpos, bmat, W->geom[i].geom, gpos + 3 * i, gmat + 9 * i);
  }
  for (int a = 0; a < W->ngeom; a++) {
    aqGeom* A = W->geom + a;
    A->cover_adr = W->ncover;
    A->cover_num = 0;
    if (A->type == mjGEOM_SPHERE) continue;
    int root = m->body_rootid[A->body];
    int nface = A->type == mjGEOM_BOX ? 6 : A->tri_num;
    for (int f = 0; f < nface; f++) {
      aqFace F;
      if (!aq_face_of(W, m, A, f, &F)) continue;
      int first = W->ncover;
      for (int b = 0; b < W->ngeom; b++) {
        const aqGeom* B = W->geom + b;
        if (b == a || B->type != mjGEOM_BOX || m->body_rootid[B->body] != root) continue;
        mjtNum C[AQ_COVER_MAXV][2];
        int q = aq_cover_by_box(&F, gpos + 3 * a, gmat + 9 * a, gpos + 3 * b, gmat + 9 * b,
                                m->geom_size + 3 * B->geom, C);
        if (q >= 3 && aq_area((const mjtNum(*)[2])C, q) > MIN_AREA &&
            aq_push_cover(W, &cap, f, 1, (const mjtNum(*)[2])C, q)) {
          status = -1;
          goto done;
        }
      }
      int last = W->ncover;
      for (int i = first; i < last; i++) {
        for (int j = i + 1; j < last; j++) {
          mjtNum C[AQ_COVER_MAXV][2];
          int q = aq_intersect((const mjtNum(*)[2])W->cover[i].P, W->cover[i].np,
                               (const mjtNum(*)[2])W->cover[j].P, W->cover[j].np, C);
          if (q >= 3 && aq_area((const mjtNum(*)[2])C, q) > MIN_AREA &&
              aq_push_cover(W, &cap, f, -1, (const mjtNum(*)[2])C, q)) {
            status = -1;
            goto done;
          }
        }
      }
    }
    A->cover_num = W->ncover - A->cover_adr;
  }
done:
  free(bpos);
  free(bmat);
  free(gpos);
  free(gmat);
  return status;
}
