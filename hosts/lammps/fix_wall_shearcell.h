// SPDX-License-Identifier: MIT OR Apache-2.0
// fix wall/shearcell: a flat wall with shearcell's wall law (shearcell_pair_shape_wall for a
// rounded polyhedron, shearcell_pair_sphere_wall for a sphere), the law of pair_style
// shearcell's pair_coeff. See fix_wall_shearcell.cpp and docs/lammps.md. Linked into LAMMPS,
// the result is GPL-2.0 (LAMMPS's licence); this file's MIT option is compatible with it.
#ifndef SHEARCELL_FIX_WALL_SHEARCELL_H
#define SHEARCELL_FIX_WALL_SHEARCELL_H

#include "fix.h"
#include "shearcell.h"

namespace LAMMPS_NS {

class FixWallShearcell : public Fix {
 public:
  FixWallShearcell(class LAMMPS *, int, char **);
  ~FixWallShearcell() override;
  int setmask() override;
  void init() override;
  void setup(int) override;
  void post_force(int) override;
  double compute_vector(int) override;
  double memory_usage() override;
  void grow_arrays(int) override;
  void copy_arrays(int, int, int) override;
  void set_arrays(int) override;
  int pack_exchange(int, double *) override;
  int unpack_exchange(int, double *) override;
  int pack_restart(int, double *) override;
  void unpack_restart(int, int) override;
  int size_restart(int) override;
  int maxsize_restart() override;

 private:
  uint32_t wall;          // a ShearcellWall: bottom, top (z), front, back (y)
  int axis;               // 2 or 1
  double normal;          // +1 or -1 along the axis
  double position0;       // the plane's position along the axis at time_origin
  double velocity[3];     // the wall's velocity (its normal part moves the plane)
  bigint time_origin;
  double **history;       // per atom: 25 doubles of shearcell history, then the touching flag
  double total[4], total_all[4];    // force on the particles (3), atoms touching
  int total_flag;
  class PairShearcell *pair;
};

}    // namespace LAMMPS_NS

#endif
