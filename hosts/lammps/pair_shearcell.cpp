// SPDX-License-Identifier: MIT OR Apache-2.0
// pair_style shearcell: shearcell's contact law for LAMMPS spheres and rounded polyhedra (see
// pair_shearcell.h and docs/lammps.md). The physics is all shearcell's
// (shearcell_pair_sphere_sphere_batch, shearcell_pair_shape_pair_batch: one call per force
// evaluation over the neighbour list's pairs); this file moves LAMMPS's per-atom data in and
// the forces out, and keeps the per-pair history in LAMMPS's
// neighbour-history fix, which carries it across neighbour rebuilds, between MPI ranks and
// into restart files.
//
//   pair_style shearcell [corrections yes|no]
//   pair_coeff * * kn K [kt_ratio R] (gamma_n G | restitution E) [gamma_t T] [mu M]
//                  [mu_roll MR] [roll_damping RD] [clip yes|no]
//                  [wall_gamma_n G | wall_restitution E] [wall_mu M] [side_wall_mu M]
//
// Units: SI (kn N/m, gamma_n and gamma_t 1/s). One law for every type pair. The wall
// keywords are the law of fix wall/shearcell (default: the particles' values).
//
// atom_style sphere: solid spheres, 7 history doubles per pair. atom_style body
// rounded/polyhedron: every body a shearcell shape made from its body-frame vertices and
// rounding radius (1-vertex bodies are spheres), 25 history doubles per pair
// (SHEARCELL_SHAPE_HISTORY_DOUBLES; a sphere-sphere pair uses the first 7).
#include "pair_shearcell.h"

#include "atom.h"
#include "atom_vec_body.h"
#include "body_rounded_polyhedron.h"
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
    maxrad(nullptr), history_size(SHEARCELL_SPHERE_HISTORY_DOUBLES), body_mode(false),
    avec(nullptr), bptr(nullptr), stamp(0)
{
  single_enable = 0;
  no_virial_fdotr_compute = 1;
  centroidstressflag = CENTROID_NOTAVAIL;
  finitecutflag = 1;
  nondefault_history_transfer = 1;
  beyond_contact = 0;
  // compute pair ID all pair shearcell: [1] touching pairs, [2] their contact points.
  nextra = 2;
  pvector = new double[nextra];
  pvector[0] = pvector[1] = 0.0;
  memset(&law, 0, sizeof(law));
  // A placeholder keeps the history fix in the input's order of fixes (replaced in init_style).
  modify->add_fix(dummy_id(instance_me) + " all DUMMY");
}

PairShearcell::~PairShearcell()
{
  if (copymode) return;
  modify->delete_fix(fix_history ? history_id(instance_me) : dummy_id(instance_me));
  if (params) shearcell_pair_params_destroy(params);
  for (auto &kv : shapes)
    if (kv.second.shape) shearcell_pair_shape_destroy(kv.second.shape);
  delete[] pvector;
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
  bool damping_given = false, wall_damping_given = false;
  double wall_mu = -1.0, side_wall_mu = -1.0;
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
    } else if (key == "wall_gamma_n" || key == "wall_restitution") {
      l.wall_damping_kind =
          key == "wall_gamma_n" ? SHEARCELL_DAMPING_RATE : SHEARCELL_DAMPING_RESTITUTION;
      l.wall_damping_value = value;
      wall_damping_given = true;
    } else if (key == "wall_mu") wall_mu = value;
    else if (key == "side_wall_mu") side_wall_mu = value;
    else if (key == "gamma_t") l.tangential_damping = value;
    else if (key == "mu") l.friction = value;
    else if (key == "mu_roll") l.rolling_friction = value;
    else if (key == "roll_damping") l.rolling_damping_ratio = value;
    else error->all(FLERR, fmt::format("pair shearcell: unknown keyword {}", key));
  }
  if (l.normal_stiffness < 0.0) error->all(FLERR, "pair shearcell: kn is required");
  if (!damping_given) error->all(FLERR, "pair shearcell: gamma_n or restitution is required");
  // The wall fields serve fix wall/shearcell (with fix wall/gran they only have to be valid).
  if (!wall_damping_given) {
    l.wall_damping_kind = l.damping_kind;
    l.wall_damping_value = l.damping_value;
  }
  l.wall_friction = wall_mu >= 0.0 ? wall_mu : l.friction;
  l.side_wall_friction = side_wall_mu >= 0.0 ? side_wall_mu : l.wall_friction;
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
  body_mode = atom->body_flag != 0;
  if (body_mode) {
    avec = (AtomVecBody *) atom->style_match("body");
    if (!avec || strcmp(avec->bptr->style, "rounded/polyhedron") != 0)
      error->all(FLERR, "pair shearcell with bodies requires atom_style body rounded/polyhedron");
    bptr = (BodyRoundedPolyhedron *) avec->bptr;
    if (!atom->radius_flag || !atom->rmass_flag || !atom->angmom_flag || !atom->torque_flag)
      error->all(FLERR, "pair shearcell requires atom attributes radius, rmass, angmom, torque");
  } else if (!atom->radius_flag || !atom->rmass_flag || !atom->omega_flag || !atom->torque_flag)
    error->all(FLERR, "pair shearcell requires atom attributes radius, rmass, omega, torque");
  const int wanted = body_mode ? SHEARCELL_SHAPE_HISTORY_DOUBLES : SHEARCELL_SPHERE_HISTORY_DOUBLES;
  if (fix_history && wanted != history_size)
    error->all(FLERR, "pair shearcell: the atom style changed since the history fix was made");
  history_size = wanted;
  if (comm->ghost_velocity == 0)
    error->all(FLERR, "pair shearcell requires ghost atoms store velocity (comm_modify vel yes)");
  if (atom->tag_enable == 0) error->all(FLERR, "pair shearcell requires atom IDs");

  const int irequest = neighbor->request(this, instance_me);
  neighbor->requests[irequest]->size = 1;
  neighbor->requests[irequest]->history = 1;

  if (fix_history == nullptr) {
    const std::string cmd =
        fmt::format("{} all NEIGH_HISTORY {}", history_id(instance_me), history_size);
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
  for (int k = 0; k < history_size; k++) target[k] = source[k];
}

double PairShearcell::memory_usage()
{
  double bytes = Pair::memory_usage();
  bytes += (double) atom_shape.capacity() * sizeof(void *);
  bytes += (double) atom_body_cache.capacity() * sizeof(ShearcellPairBody);
  bytes += (double) (atom_arm.capacity() + atom_stamp.capacity()) * sizeof(double);
  bytes += (double) sphere_bodies.capacity() * sizeof(ShearcellPairBody);
  bytes += (double) (sphere_stamp.capacity() + batch_history.capacity()) * sizeof(double);
  bytes += (double) batch_pairs.capacity() * sizeof(uint32_t);
  bytes += (double) batch_meta.capacity() * sizeof(BatchPair);
  bytes += (double) batch_out.capacity() * sizeof(ShearcellPairForce);
  return bytes;
}

void PairShearcell::compute(int eflag, int vflag)
{
  ev_init(eflag, vflag);
  pvector[0] = pvector[1] = 0.0;
  if (body_mode) compute_bodies();
  else compute_spheres();
}

void PairShearcell::compute_spheres()
{
  const int HISTORY = SHEARCELL_SPHERE_HISTORY_DOUBLES;
  // The setup force of a run evaluates the stored history without advancing it.
  const uint32_t advance = update->setupflag ? 0 : 1;
  double **x = atom->x, **v = atom->v, **f = atom->f;
  double **omega = atom->omega, **torque = atom->torque;
  const double *radius = atom->radius, *rmass = atom->rmass;
  const tagint *tag = atom->tag;
  const int nlocal = atom->nlocal, nall = atom->nlocal + atom->nghost;
  const int newton_pair = force->newton_pair;
  const int inum = list->inum;
  const int *ilist = list->ilist, *numneigh = list->numneigh;
  int **firstneigh = list->firstneigh;
  int **firsttouch = fix_history->firstflag;
  double **firsthistory = fix_history->firstvalue;

  if ((int) sphere_bodies.size() < nall) {
    sphere_bodies.resize(nall);
    sphere_stamp.resize(nall, -1);
  }
  stamp++;
  batch_pairs.clear();
  batch_meta.clear();
  batch_history.clear();
  // Collect: every pair that overlaps or has a history, with its atoms' bodies.
  for (int ii = 0; ii < inum; ii++) {
    const int i = ilist[ii];
    int *touch = firsttouch[i];
    double *histories = firsthistory[i];
    const int *jlist = firstneigh[i];
    for (int jj = 0; jj < numneigh[i]; jj++) {
      const int j = jlist[jj] & NEIGHMASK;
      double *h = &histories[HISTORY * jj];
      const double delx = x[i][0] - x[j][0], dely = x[i][1] - x[j][1], delz = x[i][2] - x[j][2];
      const double rsq = delx * delx + dely * dely + delz * delz;
      const double radsum = radius[i] + radius[j];
      if (rsq >= radsum * radsum && reinterpret_cast<ShearcellSphereHistory *>(h)->touching == 0.0) {
        touch[jj] = 0;
        memset(h, 0, sizeof(double) * HISTORY);
        continue;
      }
      for (const int k : {i, j})
        if (sphere_stamp[k] != stamp) {
          fill_body(sphere_bodies[k], k, x, v, omega, radius, rmass);
          sphere_stamp[k] = stamp;
        }
      // A is the atom of smaller ID: the history is its view, whichever rank or list order.
      const bool swap = tag[j] < tag[i];
      batch_pairs.push_back((uint32_t) (swap ? j : i));
      batch_pairs.push_back((uint32_t) (swap ? i : j));
      batch_history.insert(batch_history.end(), h, h + HISTORY);
      batch_meta.push_back(BatchPair{i, j, &touch[jj], h, swap});
    }
  }
  const size_t count = batch_meta.size();
  batch_out.resize(count);
  size_t bad = 0;
  const int status = shearcell_pair_sphere_sphere_batch(
      params, sphere_bodies.data(), (size_t) nall, batch_pairs.data(), count,
      reinterpret_cast<ShearcellSphereHistory *>(batch_history.data()), advance, batch_out.data(),
      &bad);
  check_batch(status, bad);
  // Scatter, in the list's order.
  for (size_t k = 0; k < count; k++) {
    const BatchPair &p = batch_meta[k];
    const ShearcellPairForce &out = batch_out[k];
    const int i = p.i, j = p.j;
    const bool swap = p.swap;
    keep_history(k, nlocal, HISTORY);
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
    if (evflag) {
      const double delx = x[i][0] - x[j][0], dely = x[i][1] - x[j][1], delz = x[i][2] - x[j][2];
      ev_tally_xyz(i, j, nlocal, newton_pair, 0.0, 0.0, fx, fy, fz, delx, dely, delz);
    }
  }
}

// Every local and ghost atom's shape, from its bonus data (vertices in the LAMMPS body frame
// and the rounding radius); a geometry seen before reuses its shape. Called at each
// neighbour-list build, when atoms and ghosts (and so their indices) change.
void PairShearcell::refresh_shapes()
{
  const int nall = atom->nlocal + atom->nghost;
  atom_shape.assign(nall, nullptr);
  atom_handle.assign(nall, nullptr);
  atom_body_cache.resize(nall);
  atom_arm.resize(3 * (size_t) nall);
  atom_stamp.assign(nall, -1);
  std::vector<double> key;
  for (int i = 0; i < nall; i++) {
    const int ib = atom->body[i];
    if (ib < 0)
      error->one(FLERR, fmt::format("pair shearcell: atom {} is not a body", atom->tag[i]));
    AtomVecBody::Bonus *bonus = &avec->bonus[ib];
    const int nsub = bptr->nsub(bonus);
    if (nsub == 2)
      error->one(FLERR, fmt::format("pair shearcell: atom {} is a rod (2 vertices): not supported",
                                    atom->tag[i]));
    const double *coords = bptr->coords(bonus);
    const double rounding = bptr->rounded_radius(bonus);
    key.assign(coords, coords + 3 * nsub);
    key.push_back(rounding);
    auto it = shapes.find(key);
    if (it == shapes.end()) {
      shearcell_lammps::BodyShape made;
      ShearcellMessage message;
      message.text[0] = '\0';
      const ShearcellStatus s =
          shearcell_lammps::make_body_shape(coords, nsub, rounding, made, &message);
      if (s != SHEARCELL_STATUS_OK)
        error->one(FLERR, fmt::format("pair shearcell: the shape of atom {}: {} {}", atom->tag[i],
                                      shearcell_status_string(s), message.text));
      it = shapes.emplace(key, made).first;
    }
    atom_shape[i] = &it->second;
    atom_handle[i] = it->second.shape;
  }
}

const shearcell_lammps::BodyShape *PairShearcell::shape_of(int i)
{
  const shearcell_lammps::BodyShape *s = atom_shape[i];
  if (atom_stamp[i] != stamp) {
    AtomVecBody::Bonus *bonus = &avec->bonus[atom->body[i]];
    shearcell_lammps::fill_body(atom_body_cache[i], *s, atom->x[i], atom->v[i], atom->angmom[i],
                                bonus->quat, bonus->inertia, atom->rmass[i], &atom_arm[3 * i]);
    atom_stamp[i] = stamp;
  }
  return s;
}

const ShearcellPairShape *PairShearcell::atom_body(int i, ShearcellPairBody &b, double *arm)
{
  if (!body_mode) {
    fill_body(b, i, atom->x, atom->v, atom->omega, atom->radius, atom->rmass);
    arm[0] = arm[1] = arm[2] = 0.0;
    return nullptr;
  }
  if ((int) atom_shape.size() <= i || !atom_shape[i])
    error->one(FLERR, "pair shearcell: fix wall/shearcell needs the pair computed first");
  const shearcell_lammps::BodyShape *s = shape_of(i);
  b = atom_body_cache[i];
  for (int k = 0; k < 3; k++) arm[k] = atom_arm[3 * i + k];
  return s->shape;
}

void PairShearcell::compute_bodies()
{
  const int HISTORY = SHEARCELL_SHAPE_HISTORY_DOUBLES;
  const uint32_t advance = update->setupflag ? 0 : 1;
  const int nlocal = atom->nlocal, nall = atom->nlocal + atom->nghost;
  if (neighbor->ago == 0 || (int) atom_shape.size() != nall) refresh_shapes();
  stamp++;
  double **x = atom->x, **f = atom->f, **torque = atom->torque;
  const double *radius = atom->radius;
  const tagint *tag = atom->tag;
  const int newton_pair = force->newton_pair;
  const int inum = list->inum;
  const int *ilist = list->ilist, *numneigh = list->numneigh;
  int **firstneigh = list->firstneigh;
  int **firsttouch = fix_history->firstflag;
  double **firsthistory = fix_history->firstvalue;

  batch_pairs.clear();
  batch_meta.clear();
  batch_history.clear();
  // Collect: every pair that may touch or has a history, with its atoms' bodies.
  for (int ii = 0; ii < inum; ii++) {
    const int i = ilist[ii];
    int *touch = firsttouch[i];
    double *histories = firsthistory[i];
    const int *jlist = firstneigh[i];
    for (int jj = 0; jj < numneigh[i]; jj++) {
      const int j = jlist[jj] & NEIGHMASK;
      double *h = &histories[HISTORY * jj];
      const double delx = x[i][0] - x[j][0], dely = x[i][1] - x[j][1], delz = x[i][2] - x[j][2];
      const double rsq = delx * delx + dely * dely + delz * delz;
      const double radsum = radius[i] + radius[j];
      // LAMMPS's radius of a body bounds its rounded vertices about x: beyond the sum the
      // bodies cannot touch, and a pair without history needs no call.
      if (rsq >= radsum * radsum && touch[jj] == 0) {
        memset(h, 0, sizeof(double) * HISTORY);
        continue;
      }
      shape_of(i);
      shape_of(j);
      // A is the atom of smaller ID: the history is its view, whichever rank or list order.
      const bool swap = tag[j] < tag[i];
      batch_pairs.push_back((uint32_t) (swap ? j : i));
      batch_pairs.push_back((uint32_t) (swap ? i : j));
      batch_history.insert(batch_history.end(), h, h + HISTORY);
      batch_meta.push_back(BatchPair{i, j, &touch[jj], h, swap});
    }
  }
  // Two spheres: the batch evaluates them as shearcell_pair_sphere_sphere on the first 7
  // doubles of the history.
  const size_t count = batch_meta.size();
  batch_out.resize(count);
  size_t bad = 0;
  const int status = shearcell_pair_shape_pair_batch(
      params, atom_body_cache.data(), atom_handle.data(), (size_t) nall, batch_pairs.data(),
      count, reinterpret_cast<ShearcellShapeHistory *>(batch_history.data()), advance,
      batch_out.data(), &bad);
  check_batch(status, bad);
  // Scatter, in the list's order.
  for (size_t k = 0; k < count; k++) {
    const BatchPair &p = batch_meta[k];
    const ShearcellPairForce &out = batch_out[k];
    const int i = p.i, j = p.j;
    const bool swap = p.swap;
    keep_history(k, nlocal, HISTORY);
    const double sign = swap ? -1.0 : 1.0;
    const double fi[3] = {sign * out.force[0], sign * out.force[1], sign * out.force[2]};
    const double fj[3] = {-fi[0], -fi[1], -fi[2]};
    // Torques about shearcell's centres, moved to the atoms' positions.
    double ti[3], tj[3];
    shearcell_lammps::torque_about_atom(swap ? out.torque_b : out.torque_a, &atom_arm[3 * i], fi, ti);
    shearcell_lammps::torque_about_atom(swap ? out.torque_a : out.torque_b, &atom_arm[3 * j], fj, tj);
    for (int k3 = 0; k3 < 3; k3++) {
      f[i][k3] += fi[k3];
      torque[i][k3] += ti[k3];
    }
    if (newton_pair || j < nlocal) {
      for (int k3 = 0; k3 < 3; k3++) {
        f[j][k3] += fj[k3];
        torque[j][k3] += tj[k3];
      }
    }
    if (evflag) {
      const double delx = x[i][0] - x[j][0], dely = x[i][1] - x[j][1], delz = x[i][2] - x[j][2];
      ev_tally_xyz(i, j, nlocal, newton_pair, 0.0, 0.0, fi[0], fi[1], fi[2], delx, dely, delz);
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

/* ----------------------------------------------------------------------
   A failed batch call ends the run with its message (and the first bad pair's atoms).
------------------------------------------------------------------------- */

void PairShearcell::check_batch(int status, size_t bad)
{
  if (status == SHEARCELL_STATUS_OK) return;
  if (bad < batch_meta.size())
    error->one(FLERR, fmt::format("pair shearcell: atoms {} and {}: {}", atom->tag[batch_meta[bad].i],
                                  atom->tag[batch_meta[bad].j], shearcell_status_string(status)));
  error->one(FLERR, fmt::format("pair shearcell: {}", shearcell_status_string(status)));
}

/* ----------------------------------------------------------------------
   Batch pair k's new history (`history` doubles) and touch flag back into its list entry, and its contact
   counted once (by the rank that owns A, or i's rank with newton on).
------------------------------------------------------------------------- */

void PairShearcell::keep_history(size_t k, int nlocal, int history)
{
  const BatchPair &p = batch_meta[k];
  const ShearcellPairForce &out = batch_out[k];
  memcpy(p.h, &batch_history[history * k], sizeof(double) * history);
  *p.touch = out.touching ? 1 : 0;
  if (out.points && (force->newton_pair || p.j < nlocal || !p.swap)) {
    pvector[0] += 1.0;
    pvector[1] += out.points;
  }
}
