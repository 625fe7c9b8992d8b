// SPDX-License-Identifier: MIT OR Apache-2.0
// The map from a LAMMPS `atom_style body rounded/polyhedron` atom to shearcell's per-pair
// body (docs/lammps.md, "Rounded polyhedra"). Header-only and free of LAMMPS: the pair style
// (pair_shearcell.cpp), the wall fix (fix_wall_shearcell.cpp) and the independent check
// (polycheck.cpp) use the same arithmetic.
//
// LAMMPS keeps for each body: the atom position x (its centre of mass), the quaternion q
// (w, x, y, z; body to space) of its principal axes, the principal moments I (about those
// axes), the angular momentum L (space frame) and, in its bonus data, the vertices in its body
// frame and the rounding radius (half the "rounded diameter" of the data file). shearcell
// builds the shape from those vertices (shearcell_pair_shape_create_convex: the convex hull,
// rounded), which returns the shearcell body frame within the LAMMPS body frame,
// p_lammps = t + R_f p_shearcell. A world point is then x + R_q (t + R_f p), so
//   shearcell position    = x + R_q t        (t ~ 0 when x is the centre of mass)
//   shearcell orientation = q * q_f          (quaternion product)
//   angular velocity      w = R_q (R_q^T L / I)  (componentwise division, space frame)
//   shearcell velocity    = v + w x (R_q t)
//   principal moments     I_sc[k] = sum_j R_f[j][k]^2 I[j]   (equal to I for the isotropic
//                                                             regular shapes)
// and a torque about the shearcell centre tau_c is tau_c + (R_q t) x F about x.
#ifndef SHEARCELL_LAMMPS_BODY_H
#define SHEARCELL_LAMMPS_BODY_H

#include "shearcell.h"

namespace shearcell_lammps {

// A LAMMPS body's shape: NULL shape for a 1-vertex body (a sphere of radius `radius`).
struct BodyShape {
  ShearcellPairShape *shape;
  double radius;            // rounding radius (a sphere's radius)
  double t[3];              // shearcell body origin in the LAMMPS body frame
  double qf[4];             // its rotation, (w, x, y, z)
  double rf[3][3];          // the same as a matrix
  double sphere_offset[3];  // a sphere body's vertex in the LAMMPS body frame
};

// Rotation matrix of a unit quaternion q = (w, x, y, z), body to space.
inline void quat_to_matrix(const double *q, double m[3][3])
{
  const double w = q[0], x = q[1], y = q[2], z = q[3];
  m[0][0] = w * w + x * x - y * y - z * z;
  m[0][1] = 2.0 * (x * y - w * z);
  m[0][2] = 2.0 * (x * z + w * y);
  m[1][0] = 2.0 * (x * y + w * z);
  m[1][1] = w * w - x * x + y * y - z * z;
  m[1][2] = 2.0 * (y * z - w * x);
  m[2][0] = 2.0 * (x * z - w * y);
  m[2][1] = 2.0 * (y * z + w * x);
  m[2][2] = w * w - x * x - y * y + z * z;
}

inline void matvec(const double m[3][3], const double *v, double *out)
{
  for (int k = 0; k < 3; k++) out[k] = m[k][0] * v[0] + m[k][1] * v[1] + m[k][2] * v[2];
}

inline void transpose_matvec(const double m[3][3], const double *v, double *out)
{
  for (int k = 0; k < 3; k++) out[k] = m[0][k] * v[0] + m[1][k] * v[1] + m[2][k] * v[2];
}

inline void cross(const double *a, const double *b, double *out)
{
  out[0] = a[1] * b[2] - a[2] * b[1];
  out[1] = a[2] * b[0] - a[0] * b[2];
  out[2] = a[0] * b[1] - a[1] * b[0];
}

// Hamilton product a * b of (w, x, y, z) quaternions.
inline void quat_multiply(const double *a, const double *b, double *out)
{
  out[0] = a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3];
  out[1] = a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2];
  out[2] = a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1];
  out[3] = a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0];
}

// Space-frame angular velocity of angular momentum L for principal moments I about the axes
// of q (a zero moment gives zero rate about its axis, as LAMMPS does).
inline void angular_velocity(const double *angmom, const double *q, const double *inertia,
                             double *omega)
{
  double m[3][3], wb[3];
  quat_to_matrix(q, m);
  transpose_matvec(m, angmom, wb);
  for (int k = 0; k < 3; k++) wb[k] = inertia[k] == 0.0 ? 0.0 : wb[k] / inertia[k];
  matvec(m, wb, omega);
}

// Make the shape of a body from its nsub vertices (LAMMPS body frame) and rounding radius.
// Returns the shearcell status; `message` receives the reason of a failure.
inline ShearcellStatus make_body_shape(const double *coords, int nsub, double rounding,
                                       BodyShape &out, ShearcellMessage *message)
{
  out.shape = nullptr;
  out.radius = rounding;
  for (int k = 0; k < 3; k++) out.t[k] = out.sphere_offset[k] = 0.0;
  out.qf[0] = 1.0;
  out.qf[1] = out.qf[2] = out.qf[3] = 0.0;
  if (nsub == 1) {
    for (int k = 0; k < 3; k++) out.sphere_offset[k] = coords[k];
    quat_to_matrix(out.qf, out.rf);
    return SHEARCELL_STATUS_OK;
  }
  ShearcellBodyFrame frame;
  const ShearcellStatus s =
      shearcell_pair_shape_create_convex(coords, (size_t) nsub, rounding, &out.shape, &frame, message);
  if (s != SHEARCELL_STATUS_OK) return s;
  for (int k = 0; k < 3; k++) out.t[k] = frame.translation[k];
  out.qf[0] = frame.rotation[3];
  out.qf[1] = frame.rotation[0];
  out.qf[2] = frame.rotation[1];
  out.qf[3] = frame.rotation[2];
  quat_to_matrix(out.qf, out.rf);
  return SHEARCELL_STATUS_OK;
}

// shearcell's view of a LAMMPS body atom. LAMMPS's velocity Verlet has only the mid-step
// velocity at force time: it is both the dashpots' and the springs' velocity (as in LAMMPS's
// granular styles). `arm` receives R_q t (the shearcell centre relative to x).
inline void fill_body(ShearcellPairBody &b, const BodyShape &s, const double *x, const double *v,
                      const double *angmom, const double *q, const double *inertia, double mass,
                      double *arm)
{
  double m[3][3], omega[3], wxr[3];
  quat_to_matrix(q, m);
  angular_velocity(angmom, q, inertia, omega);
  matvec(m, s.shape ? s.t : s.sphere_offset, arm);
  cross(omega, arm, wxr);
  for (int k = 0; k < 3; k++) {
    b.position[k] = x[k] + arm[k];
    b.velocity[k] = b.half_velocity[k] = v[k] + wxr[k];
    b.angular_velocity[k] = b.half_angular_velocity[k] = omega[k];
    b.inertia[k] = s.rf[0][k] * s.rf[0][k] * inertia[0] + s.rf[1][k] * s.rf[1][k] * inertia[1] +
        s.rf[2][k] * s.rf[2][k] * inertia[2];
  }
  if (s.shape) {
    double qs[4];
    quat_multiply(q, s.qf, qs);
    b.orientation[0] = qs[1];
    b.orientation[1] = qs[2];
    b.orientation[2] = qs[3];
    b.orientation[3] = qs[0];
  } else {
    b.orientation[0] = b.orientation[1] = b.orientation[2] = 0.0;
    b.orientation[3] = 1.0;
  }
  b.radius = s.radius;
  b.mass = mass;
}

// Torque about x from a torque about the shearcell centre (x + arm) of a body receiving force f.
inline void torque_about_atom(const double *tau_c, const double *arm, const double *f, double *tau)
{
  double c[3];
  cross(arm, f, c);
  for (int k = 0; k < 3; k++) tau[k] = tau_c[k] + c[k];
}

}    // namespace shearcell_lammps

#endif
