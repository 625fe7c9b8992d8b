// SPDX-License-Identifier: MIT OR Apache-2.0
// fix wall/shearcell: one flat wall of shearcell's cell in LAMMPS, with shearcell's wall law
// (the pair_coeff of pair_style shearcell: kn, wall_gamma_n | wall_restitution, wall_mu,
// side_wall_mu, ...). Requires pair_style shearcell.
//
//   fix ID group wall/shearcell WALL POSITION [velocity VX VY VZ]
//     WALL = bottom (plane z = POSITION, particles above), top (z, below),
//            front (y, particles at larger y), back (y, smaller y); bottom and top use
//            wall_mu, front and back side_wall_mu (shearcell's ShearcellWall ids)
//     velocity: the wall's velocity, m/s (default 0); its tangential part shears, its normal
//            part moves the plane from POSITION at the time the fix is defined
//
// Per-atom history (25 doubles, a sphere uses the first 7, and a touching flag) moves with
// the atoms between ranks and is written to restart files (define the fix again, same ID,
// after read_restart). compute_vector: the force on the group's atoms from this wall
// (1..3, N, summed over ranks) and the number of atoms touching it (4).
#include "fix_wall_shearcell.h"

#include "atom.h"
#include "domain.h"
#include "error.h"
#include "force.h"
#include "memory.h"
#include "neighbor.h"
#include "pair_shearcell.h"
#include "update.h"

#include <cmath>
#include <cstring>

using namespace LAMMPS_NS;
using namespace FixConst;

namespace {
constexpr int HISTORY = SHEARCELL_SHAPE_HISTORY_DOUBLES;
constexpr int STORED = HISTORY + 1;    // + the touching flag
}    // namespace

FixWallShearcell::FixWallShearcell(LAMMPS *lmp, int narg, char **arg) :
    Fix(lmp, narg, arg), history(nullptr), total_flag(0), pair(nullptr)
{
  if (narg != 5 && narg != 9)
    error->all(FLERR, "fix wall/shearcell: WALL POSITION [velocity VX VY VZ]");
  if (strcmp(arg[3], "bottom") == 0) {
    wall = SHEARCELL_WALL_BOTTOM; axis = 2; normal = 1.0;
  } else if (strcmp(arg[3], "top") == 0) {
    wall = SHEARCELL_WALL_TOP; axis = 2; normal = -1.0;
  } else if (strcmp(arg[3], "front") == 0) {
    wall = SHEARCELL_WALL_FRONT; axis = 1; normal = 1.0;
  } else if (strcmp(arg[3], "back") == 0) {
    wall = SHEARCELL_WALL_BACK; axis = 1; normal = -1.0;
  } else
    error->all(FLERR, fmt::format("fix wall/shearcell: WALL is bottom, top, front or back, not {}",
                                  arg[3]));
  position0 = utils::numeric(FLERR, arg[4], false, lmp);
  velocity[0] = velocity[1] = velocity[2] = 0.0;
  if (narg == 9) {
    if (strcmp(arg[5], "velocity") != 0)
      error->all(FLERR, fmt::format("fix wall/shearcell: unknown keyword {}", arg[5]));
    for (int k = 0; k < 3; k++) velocity[k] = utils::numeric(FLERR, arg[6 + k], false, lmp);
  }
  if (domain->periodicity[axis])
    error->all(FLERR, "fix wall/shearcell: the wall's dimension must not be periodic");
  vector_flag = 1;
  size_vector = 4;
  global_freq = 1;
  extvector = 1;
  restart_peratom = 1;
  create_attribute = 1;
  grow_arrays(atom->nmax);
  atom->add_callback(Atom::GROW);
  atom->add_callback(Atom::RESTART);
  for (int i = 0; i < atom->nlocal; i++) set_arrays(i);
  time_origin = update->ntimestep;
  for (int k = 0; k < 4; k++) total[k] = total_all[k] = 0.0;
}

FixWallShearcell::~FixWallShearcell()
{
  atom->delete_callback(id, Atom::GROW);
  atom->delete_callback(id, Atom::RESTART);
  memory->destroy(history);
}

int FixWallShearcell::setmask() { return POST_FORCE; }

void FixWallShearcell::init()
{
  pair = dynamic_cast<PairShearcell *>(force->pair_match("shearcell", 1));
  if (!pair) error->all(FLERR, "fix wall/shearcell requires pair_style shearcell");
}

void FixWallShearcell::setup(int vflag)
{
  if (utils::strmatch(update->integrate_style, "^verlet")) post_force(vflag);
}

void FixWallShearcell::post_force(int /*vflag*/)
{
  // The setup force of a run evaluates the stored history without advancing it.
  const uint32_t advance = update->setupflag ? 0 : 1;
  const double elapsed = (update->ntimestep - time_origin) * update->dt;
  ShearcellPairWall w;
  memset(&w, 0, sizeof(w));
  w.normal[axis] = normal;
  // Signed distance of the plane from the origin along its normal.
  w.offset = normal * (position0 + velocity[axis] * elapsed);
  for (int k = 0; k < 3; k++) w.velocity[k] = w.half_velocity[k] = velocity[k];
  w.wall = wall;
  const ShearcellPairParams *params = pair->pair_params();

  double **x = atom->x, **f = atom->f, **torque = atom->torque;
  const double *radius = atom->radius;
  const int *mask = atom->mask;
  const int nlocal = atom->nlocal;
  total_flag = 0;
  for (int k = 0; k < 4; k++) total[k] = 0.0;
  ShearcellPairBody b;
  ShearcellPairForce out;
  double arm[3];
  for (int i = 0; i < nlocal; i++) {
    if (!(mask[i] & groupbit)) continue;
    double *h = history[i];
    // LAMMPS's radius bounds the body about x: beyond it the body cannot reach the plane.
    const double distance = normal * x[i][axis] - w.offset;
    if (distance >= radius[i] && h[HISTORY] == 0.0) continue;
    const ShearcellPairShape *shape = pair->atom_body(i, b, arm);
    const int status = shape
        ? shearcell_pair_shape_wall(params, &b, shape, &w,
                                    reinterpret_cast<ShearcellShapeHistory *>(h), advance, &out)
        : shearcell_pair_sphere_wall(params, &b, &w, reinterpret_cast<ShearcellSphereHistory *>(h),
                                     advance, &out);
    if (status != SHEARCELL_STATUS_OK)
      error->one(FLERR, fmt::format("fix wall/shearcell: atom {}: {}", atom->tag[i],
                                    shearcell_status_string(status)));
    h[HISTORY] = out.touching ? 1.0 : 0.0;
    double tau[3];
    shearcell_lammps::torque_about_atom(out.torque_a, arm, out.force, tau);
    for (int k = 0; k < 3; k++) {
      f[i][k] += out.force[k];
      torque[i][k] += tau[k];
      total[k] += out.force[k];
    }
    if (out.points) total[3] += 1.0;
  }
}

double FixWallShearcell::compute_vector(int n)
{
  if (total_flag == 0) {
    MPI_Allreduce(total, total_all, 4, MPI_DOUBLE, MPI_SUM, world);
    total_flag = 1;
  }
  return total_all[n];
}

double FixWallShearcell::memory_usage()
{
  return (double) atom->nmax * STORED * sizeof(double);
}

void FixWallShearcell::grow_arrays(int nmax) { memory->grow(history, nmax, STORED, "wall/shearcell:history"); }

void FixWallShearcell::copy_arrays(int i, int j, int /*delflag*/)
{
  for (int m = 0; m < STORED; m++) history[j][m] = history[i][m];
}

void FixWallShearcell::set_arrays(int i)
{
  for (int m = 0; m < STORED; m++) history[i][m] = 0.0;
}

int FixWallShearcell::pack_exchange(int i, double *buf)
{
  for (int m = 0; m < STORED; m++) buf[m] = history[i][m];
  return STORED;
}

int FixWallShearcell::unpack_exchange(int nlocal, double *buf)
{
  for (int m = 0; m < STORED; m++) history[nlocal][m] = buf[m];
  return STORED;
}

int FixWallShearcell::pack_restart(int i, double *buf)
{
  // buf[0] is the count, as other fixes read it to skip this one.
  buf[0] = STORED + 1;
  for (int m = 0; m < STORED; m++) buf[1 + m] = history[i][m];
  return STORED + 1;
}

void FixWallShearcell::unpack_restart(int nlocal, int nth)
{
  double **extra = atom->extra;
  int m = 0;
  for (int i = 0; i < nth; i++) m += static_cast<int>(extra[nlocal][m]);
  m++;
  for (int k = 0; k < STORED; k++) history[nlocal][k] = extra[nlocal][m++];
}

int FixWallShearcell::size_restart(int /*nlocal*/) { return STORED + 1; }

int FixWallShearcell::maxsize_restart() { return STORED + 1; }
