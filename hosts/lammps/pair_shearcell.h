// SPDX-License-Identifier: MIT OR Apache-2.0
// pair_style shearcell: shearcell's contact law (Langston, Ai & Yu 2013, Table 1) for LAMMPS
// granular spheres (atom_style sphere) and rounded polyhedra (atom_style body
// rounded/polyhedron), through the per-pair C ABI of include/shearcell.h. Built and linked by
// hosts/lammps/build.sh; see docs/lammps.md. Linked into LAMMPS, the result is GPL-2.0
// (LAMMPS's licence); this file's MIT option is compatible with it.
#ifndef SHEARCELL_PAIR_SHEARCELL_H
#define SHEARCELL_PAIR_SHEARCELL_H

#include "pair.h"
#include "shearcell.h"
#include "shearcell_lammps_body.h"

#include <map>
#include <vector>

namespace LAMMPS_NS {

class PairShearcell : public Pair {
 public:
  explicit PairShearcell(class LAMMPS *);
  ~PairShearcell() override;
  void compute(int, int) override;
  void settings(int, char **) override;
  void coeff(int, char **) override;
  void init_style() override;
  double init_one(int, int) override;
  void reset_dt() override;
  void write_restart(FILE *) override;
  void read_restart(FILE *) override;
  void write_restart_settings(FILE *) override;
  void read_restart_settings(FILE *) override;
  // The history of a pair is the view of the atom of smaller ID: copied as is.
  void transfer_history(double *, double *) override;
  double memory_usage() override;

  // For fix wall/shearcell: the law, the mode, and shearcell's view of local atom i (its
  // shape, NULL for a sphere, and the arm from x to shearcell's centre).
  const ShearcellPairParams *pair_params() const { return params; }
  bool bodies() const { return body_mode; }
  const ShearcellPairShape *atom_body(int i, ShearcellPairBody &b, double *arm);

 private:
  ShearcellContactLaw law;    // from pair_coeff * *
  int corrections;            // 0: plain spring-dashpot (gran/hooke/history); 1: the cell's
  ShearcellPairParams *params;
  class FixNeighHistory *fix_history;
  double *onerad, *maxrad;    // per type: largest radius here / anywhere
  int history_size;           // doubles per pair: 7 (spheres), 25 (bodies)

  // atom_style body rounded/polyhedron: one shearcell shape per distinct body geometry
  // (body-frame vertices and rounding), found for every local and ghost atom at each
  // neighbour-list build.
  bool body_mode;
  class AtomVecBody *avec;
  class BodyRoundedPolyhedron *bptr;
  std::map<std::vector<double>, shearcell_lammps::BodyShape> shapes;
  std::vector<const shearcell_lammps::BodyShape *> atom_shape;
  std::vector<ShearcellPairBody> atom_body_cache;
  std::vector<double> atom_arm;
  std::vector<bigint> atom_stamp;
  bigint stamp;
  std::vector<const ShearcellPairShape *> atom_handle;    // atom_shape[i]->shape

  // One batched call per force evaluation (shearcell_pair_*_batch): the pairs that need a
  // call, collected from the whole neighbour list, then their results scattered back.
  struct BatchPair {
    int i, j;       // LAMMPS's atoms (i owns the list entry)
    int *touch;     // the list entry's touch flag
    double *h;      // the list entry's history
    bool swap;      // A is j (the atom of smaller ID)
  };
  std::vector<ShearcellPairBody> sphere_bodies;    // atom_style sphere: filled when used
  std::vector<bigint> sphere_stamp;
  std::vector<uint32_t> batch_pairs;
  std::vector<BatchPair> batch_meta;
  std::vector<double> batch_history;
  std::vector<ShearcellPairForce> batch_out;

  void allocate();
  void make_params();
  void refresh_shapes();
  const shearcell_lammps::BodyShape *shape_of(int i);
  void compute_spheres();
  void compute_bodies();
  void check_batch(int status, size_t bad);
  void keep_history(size_t k, int nlocal, int history);
};

}    // namespace LAMMPS_NS

#endif
