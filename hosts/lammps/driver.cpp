// SPDX-License-Identifier: MIT OR Apache-2.0
// lmp_shearcell: LAMMPS (the installed liblammps, unchanged) with pair_style shearcell and
// fix wall/shearcell registered. Debian's LAMMPS 2021 has no PLUGIN package, so the style is added to the
// pair-style map before the input runs. Arguments are lmp's (-in FILE, -var NAME VALUE, ...).
#include "fix_wall_shearcell.h"
#include "force.h"
#include "input.h"
#include "lammps.h"
#include "modify.h"
#include "pair_shearcell.h"

#include <mpi.h>

using namespace LAMMPS_NS;

static Pair *make_pair_shearcell(LAMMPS *lmp) { return new PairShearcell(lmp); }
static Fix *make_fix_wall_shearcell(LAMMPS *lmp, int narg, char **arg)
{
  return new FixWallShearcell(lmp, narg, arg);
}

int main(int argc, char **argv)
{
  MPI_Init(&argc, &argv);
  auto *lmp = new LAMMPS(argc, argv, MPI_COMM_WORLD);
  (*lmp->force->pair_map)["shearcell"] = &make_pair_shearcell;
  (*lmp->modify->fix_map)["wall/shearcell"] = &make_fix_wall_shearcell;
  lmp->input->file();
  delete lmp;
  MPI_Finalize();
  return 0;
}
