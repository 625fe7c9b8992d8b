// SPDX-License-Identifier: MIT OR Apache-2.0
// pair_style shearcell: shearcell's contact law (Langston, Ai & Yu 2013, Table 1) for LAMMPS
// granular spheres, through the per-pair C ABI of include/shearcell.h. Built and linked by
// hosts/lammps/build.sh; see docs/lammps.md. Linked into LAMMPS, the result is GPL-2.0
// (LAMMPS's licence); this file's MIT option is compatible with it.
#ifndef SHEARCELL_PAIR_SHEARCELL_H
#define SHEARCELL_PAIR_SHEARCELL_H

#include "pair.h"
#include "shearcell.h"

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

 private:
  ShearcellContactLaw law;    // from pair_coeff * *
  int corrections;            // 0: plain spring-dashpot (gran/hooke/history); 1: the cell's
  ShearcellPairParams *params;
  class FixNeighHistory *fix_history;
  double *onerad, *maxrad;    // per type: largest radius here / anywhere

  void allocate();
  void make_params();
};

}    // namespace LAMMPS_NS

#endif
