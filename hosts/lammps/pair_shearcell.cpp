// SPDX-License-Identifier: MIT OR Apache-2.0
// pair_style shearcell: shearcell's sphere contact law for LAMMPS (see pair_shearcell.h and
// docs/lammps.md). The physics is all shearcell's (shearcell_pair_sphere_sphere); this file
// moves LAMMPS's per-atom data in and the forces out, and keeps the per-pair history in
// LAMMPS's neighbour-history fix, which carries it across neighbour rebuilds, between MPI
// ranks and into restart files.
//
//   pair_style shearcell [corrections yes|no]
//   pair_coeff * * kn K [kt_ratio R] (gamma_n G | restitution E) [gamma_t T] [mu M]
//                  [mu_roll MR] [roll_damping RD] [clip yes|no]
//
// Units: SI (kn N/m, gamma_n and gamma_t 1/s). One law for every type pair.
#include "pair_shearcell.h"

#include "atom.h"
#include "comm.h"
#include "error.h"
#include "fix.h"
#include "fix_neigh_history.h"
#include "force.h"
#include "memory.h"
#include "modify.h"
#include "neigh_list.h"
#include "neigh_request.h"
#include "neighbor.h"
#include "update.h"

#include <cstring>
#include <string>

using namespace LAMMPS_NS;

namespace {

constexpr int HISTORY = SHEARCELL_SPHERE_HISTORY_DOUBLES;

// The shearcell view of LAMMPS atom i: a solid sphere (I = 0.4 m r^2, as fix nve/sphere).
// LAMMPS's velocity Verlet has only the mid-step velocity at force time: it is both the
// dashpots' and the springs' velocity, as in LAMMPS's granular styles.
void fill_body(ShearcellPairBody &b, int i, double **x, double **v, double **omega,
               const double *radius, const double *rmass)
{
  const double r = radius[i], m = rmass[i], inertia = 0.4 * m * r * r;
  for (int k = 0; k < 3; k++) {
    b.position[k] = x[i][k];
    b.velocity[k] = b.half_velocity[k] = v[i][k];
    b.angular_velocity[k] = b.half_angular_velocity[k] = omega[i][k];
    b.inertia[k] = inertia;
  }
  b.orientation[0] = b.orientation[1] = b.orientation[2] = 0.0;
  b.orientation[3] = 1.0;
  b.radius = r;
  b.mass = m;
}

bool yes_no(const char *word, Error *error, const char *what)
{
  if (strcmp(word, "yes") == 0) return true;
  if (strcmp(word, "no") == 0) return false;
  error->all(FLERR, fmt::format("pair shearcell: {} must be yes or no, got {}", what, word));
  return false;
}

std::string dummy_id(int instance) { return "NEIGH_HISTORY_SC_DUMMY" + std::to_string(instance); }
std::string history_id(int instance) { return "NEIGH_HISTORY_SC" + std::to_string(instance); }

}    // namespace

PairShearcell::PairShearcell(LAMMPS *lmp) :
    Pair(lmp), corrections(0), params(nullptr), fix_history(nullptr), onerad(nullptr),
    maxrad(nullptr)
{
  single_enable = 0;
  no_virial_fdotr_compute = 1;
  centroidstressflag = CENTROID_NOTAVAIL;
  finitecutflag = 1;
  nondefault_history_transfer = 1;
  beyond_contact = 0;
  memset(&law, 0, sizeof(law));
  // A placeholder keeps the history fix in the input's order of fixes (replaced in init_style).
  modify->add_fix(dummy_id(instance_me) + " all DUMMY");
}

PairShearcell::~PairShearcell()
{
  if (copymode) return;
  modify->delete_fix(fix_history ? history_id(instance_me) : dummy_id(instance_me));
  if (params) shearcell_pair_params_destroy(params);
  if (allocated) {
    memory->destroy(setflag);
    memory->destroy(cutsq);
    delete[] onerad;
    delete[] maxrad;
  }
}

void PairShearcell::allocate()
{
  allocated = 1;
  const int n = atom->ntypes;
  memory->create(setflag, n + 1, n + 1, "pair:setflag");
  for (int i = 1; i <= n; i++)
    for (int j = i; j <= n; j++) setflag[i][j] = 0;
  memory->create(cutsq, n + 1, n + 1, "pair:cutsq");
  onerad = new double[n + 1];
  maxrad = new double[n + 1];
}

void PairShearcell::settings(int narg, char **arg)
{
  corrections = 0;
  for (int k = 0; k < narg; k += 2) {
    if (k + 1 >= narg || strcmp(arg[k], "corrections") != 0)
      error->all(FLERR, "pair_style shearcell [corrections yes|no]");
    corrections = yes_no(arg[k + 1], error, "corrections") ? 1 : 0;
  }
}

void PairShearcell::coeff(int narg, char **arg)
{
  if (narg < 2) error->all(FLERR, "Incorrect args for pair coefficients");
  if (!allocated) allocate();
  int ilo, ihi, jlo, jhi;
  utils::bounds(FLERR, arg[0], 1, atom->ntypes, ilo, ihi, error);
  utils::bounds(FLERR, arg[1], 1, atom->ntypes, jlo, jhi, error);
  if (ilo != 1 || jlo != 1 || ihi != atom->ntypes || jhi != atom->ntypes)
    error->all(FLERR, "pair shearcell: one law for all types: use pair_coeff * * ...");

  ShearcellContactLaw l;
  memset(&l, 0, sizeof(l));
  l.tangential_stiffness_ratio = 2.0 / 7.0;
  l.normal_stiffness = -1.0;
  bool damping_given = false;
  for (int k = 2; k < narg; k += 2) {
    if (k + 1 >= narg) error->all(FLERR, fmt::format("pair shearcell: {} needs a value", arg[k]));
    const std::string key = arg[k];
    const char *word = arg[k + 1];
    if (key == "clip") {
      l.clip_normal_force = yes_no(word, error, "clip") ? 1 : 0;
      continue;
    }
    const double value = utils::numeric(FLERR, word, false, lmp);
    if (key == "kn") l.normal_stiffness = value;
    else if (key == "kt_ratio") l.tangential_stiffness_ratio = value;
    else if (key == "gamma_n" || key == "restitution") {
      l.damping_kind = key == "gamma_n" ? SHEARCELL_DAMPING_RATE : SHEARCELL_DAMPING_RESTITUTION;
      l.damping_value = value;
      damping_given = true;
    } else if (key == "gamma_t") l.tangential_damping = value;
    else if (key == "mu") l.friction = value;
    else if (key == "mu_roll") l.rolling_friction = value;
    else if (key == "roll_damping") l.rolling_damping_ratio = value;
    else error->all(FLERR, fmt::format("pair shearcell: unknown keyword {}", key));
  }
  if (l.normal_stiffness < 0.0) error->all(FLERR, "pair shearcell: kn is required");
  if (!damping_given) error->all(FLERR, "pair shearcell: gamma_n or restitution is required");
  // Walls are LAMMPS's (fix wall/gran): the wall fields only have to be valid.
  l.wall_damping_kind = l.damping_kind;
  l.wall_damping_value = l.damping_value;
  l.wall_friction = l.side_wall_friction = l.friction;
  law = l;
  for (int i = 1; i <= atom->ntypes; i++)
    for (int j = i; j <= atom->ntypes; j++) setflag[i][j] = 1;
  // Check the law now, at the pair_coeff line (the time step is checked again at init).
  make_params();
}

void PairShearcell::make_params()
{
  ShearcellPairParams *made = nullptr;
  ShearcellMessage message;
  const int status = shearcell_pair_params_create(&law, update->dt, SHEARCELL_MANIFOLD_MULTI_POINT,
                                                  corrections, &made, &message);
  if (status != SHEARCELL_STATUS_OK)
    error->all(FLERR, fmt::format("pair shearcell: {}", message.text));
  if (params) shearcell_pair_params_destroy(params);
  params = made;
}

void PairShearcell::init_style()
{
  if (!atom->radius_flag || !atom->rmass_flag || !atom->omega_flag || !atom->torque_flag)
    error->all(FLERR, "pair shearcell requires atom attributes radius, rmass, omega, torque");
  if (comm->ghost_velocity == 0)
    error->all(FLERR, "pair shearcell requires ghost atoms store velocity (comm_modify vel yes)");
  if (atom->tag_enable == 0) error->all(FLERR, "pair shearcell requires atom IDs");

  const int irequest = neighbor->request(this, instance_me);
  neighbor->requests[irequest]->size = 1;
  neighbor->requests[irequest]->history = 1;

  if (fix_history == nullptr) {
    const std::string cmd = fmt::format("{} all NEIGH_HISTORY {}", history_id(instance_me), HISTORY);
    fix_history = (FixNeighHistory *) modify->replace_fix(dummy_id(instance_me), cmd, 1);
    fix_history->pair = this;
  }
  const int ifix = modify->find_fix(history_id(instance_me));
  if (ifix < 0) error->all(FLERR, "pair shearcell: its neighbour-history fix is missing");
  fix_history = (FixNeighHistory *) modify->fix[ifix];

  const int n = atom->ntypes;
  for (int t = 1; t <= n; t++) onerad[t] = 0.0;
  for (int i = 0; i < atom->nlocal; i++)
    onerad[atom->type[i]] = MAX(onerad[atom->type[i]], atom->radius[i]);
  MPI_Allreduce(&onerad[1], &maxrad[1], n, MPI_DOUBLE, MPI_MAX, world);
  make_params();
}

double PairShearcell::init_one(int i, int j)
{
  if (!allocated) allocate();
  return maxrad[i] + maxrad[j];
}

void PairShearcell::reset_dt() { make_params(); }

void PairShearcell::transfer_history(double *source, double *target)
{
  for (int k = 0; k < HISTORY; k++) target[k] = source[k];
}

void PairShearcell::compute(int eflag, int vflag)
{
  ev_init(eflag, vflag);
  // The setup force of a run evaluates the stored history without advancing it.
  const uint32_t advance = update->setupflag ? 0 : 1;
  double **x = atom->x, **v = atom->v, **f = atom->f;
  double **omega = atom->omega, **torque = atom->torque;
  const double *radius = atom->radius, *rmass = atom->rmass;
  const tagint *tag = atom->tag;
  const int nlocal = atom->nlocal, newton_pair = force->newton_pair;
  const int inum = list->inum;
  const int *ilist = list->ilist, *numneigh = list->numneigh;
  int **firstneigh = list->firstneigh;
  int **firsttouch = fix_history->firstflag;
  double **firsthistory = fix_history->firstvalue;

  ShearcellPairBody bi, bj;
  ShearcellPairForce out;
  for (int ii = 0; ii < inum; ii++) {
    const int i = ilist[ii];
    int *touch = firsttouch[i];
    double *histories = firsthistory[i];
    const int *jlist = firstneigh[i];
    bool filled = false;
    for (int jj = 0; jj < numneigh[i]; jj++) {
      const int j = jlist[jj] & NEIGHMASK;
      double *h = &histories[HISTORY * jj];
      const double delx = x[i][0] - x[j][0], dely = x[i][1] - x[j][1], delz = x[i][2] - x[j][2];
      const double rsq = delx * delx + dely * dely + delz * delz;
      const double radsum = radius[i] + radius[j];
      auto *history = reinterpret_cast<ShearcellSphereHistory *>(h);
      if (rsq >= radsum * radsum && history->touching == 0.0) {
        touch[jj] = 0;
        memset(h, 0, sizeof(double) * HISTORY);
        continue;
      }
      if (!filled) {
        fill_body(bi, i, x, v, omega, radius, rmass);
        filled = true;
      }
      fill_body(bj, j, x, v, omega, radius, rmass);
      // A is the atom of smaller ID: the history is its view, whichever rank or list order.
      const bool swap = tag[j] < tag[i];
      const int status = shearcell_pair_sphere_sphere(params, swap ? &bj : &bi, swap ? &bi : &bj,
                                                      history, advance, &out);
      if (status != SHEARCELL_STATUS_OK)
        error->one(FLERR, fmt::format("pair shearcell: atoms {} and {}: {}", tag[i], tag[j],
                                      shearcell_status_string(status)));
      touch[jj] = out.touching ? 1 : 0;
      const double sign = swap ? -1.0 : 1.0;
      const double fx = sign * out.force[0], fy = sign * out.force[1], fz = sign * out.force[2];
      const double *ti = swap ? out.torque_b : out.torque_a;
      const double *tj = swap ? out.torque_a : out.torque_b;
      f[i][0] += fx;
      f[i][1] += fy;
      f[i][2] += fz;
      torque[i][0] += ti[0];
      torque[i][1] += ti[1];
      torque[i][2] += ti[2];
      if (newton_pair || j < nlocal) {
        f[j][0] -= fx;
        f[j][1] -= fy;
        f[j][2] -= fz;
        torque[j][0] += tj[0];
        torque[j][1] += tj[1];
        torque[j][2] += tj[2];
      }
      if (evflag) ev_tally_xyz(i, j, nlocal, newton_pair, 0.0, 0.0, fx, fy, fz, delx, dely, delz);
    }
  }
}

void PairShearcell::write_restart(FILE *fp)
{
  write_restart_settings(fp);
  for (int i = 1; i <= atom->ntypes; i++)
    for (int j = i; j <= atom->ntypes; j++) fwrite(&setflag[i][j], sizeof(int), 1, fp);
}

void PairShearcell::read_restart(FILE *fp)
{
  read_restart_settings(fp);
  allocate();
  for (int i = 1; i <= atom->ntypes; i++)
    for (int j = i; j <= atom->ntypes; j++) {
      if (comm->me == 0) utils::sfread(FLERR, &setflag[i][j], sizeof(int), 1, fp, nullptr, error);
      MPI_Bcast(&setflag[i][j], 1, MPI_INT, 0, world);
    }
}

void PairShearcell::write_restart_settings(FILE *fp)
{
  fwrite(&law, sizeof(law), 1, fp);
  fwrite(&corrections, sizeof(int), 1, fp);
}

void PairShearcell::read_restart_settings(FILE *fp)
{
  if (comm->me == 0) {
    utils::sfread(FLERR, &law, sizeof(law), 1, fp, nullptr, error);
    utils::sfread(FLERR, &corrections, sizeof(int), 1, fp, nullptr, error);
  }
  MPI_Bcast(&law, sizeof(law), MPI_BYTE, 0, world);
  MPI_Bcast(&corrections, 1, MPI_INT, 0, world);
}
