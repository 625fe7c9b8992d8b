// SPDX-License-Identifier: MIT OR Apache-2.0
// polypack: the poly1000 scene of docs/lammps.md (500 rounded tetrahedra + 500 rounded
// octahedra, the paper's shapes, density and Table 1 law) through shearcell's own cell
// (C ABI only; no LAMMPS in here).
//
//   polypack make  PACKING [seed]        prepare a packing with the cell (placement, the
//                                        paper's dense protocol on a short clock) -> PACKING
//   polypack data  PACKING DATAFILE [mm] the packing as a LAMMPS data file for
//                                        atom_style body rounded/polyhedron (+ DATAFILE.in,
//                                        the scene's variables for in.poly1000); SI, or with
//                                        mm in millimetres, grams and milliseconds (units lj,
//                                        for LAMMPS's own body/rounded/polyhedron, whose
//                                        geometry tolerances are absolute: 1e-3 length units)
//   polypack bench PACKING STEPS         the scene in the cell: the packing at rest, walls
//                                        fixed in z, bottom/top sliding at +-v_w; CPU time
//   polypack forces PACKING DUMP         the cell's forces on the packing at rest, per
//                                        particle (id fx fy fz tqx tqy tqz, a LAMMPS dump frame)
//   polypack perturb PACKING STEPS DX    the bench scene and the same with particle 500 moved
//                                        by DX along x: their largest position difference
//
// The packing file is text: "key value" header lines, then one line per particle:
//   kind x y z qx qy qz qw      (kind 0 tetrahedron, 1 octahedron; quaternion body to world)
// Built by hosts/lammps/build.sh (g++, linked against libshearcell.a).
#include "shearcell.h"

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <map>
#include <string>
#include <vector>

#include <sys/resource.h>

namespace {

constexpr size_t PARTICLES = 1000;
constexpr double DENSITY = 2600.0;
constexpr double ROUNDING = 0.0005;                    // the paper's 0.05 cm
constexpr double TETRA_CORE = 0.005 - 3.0 * ROUNDING;  // core circumradius 0.35 cm
constexpr double DT_FRACTION = 0.15;                   // the mix sample's time step fraction
constexpr double SHEAR_RATE = 0.1;                     // 1/s, the paper's

[[noreturn]] void die(const std::string &what)
{
  fprintf(stderr, "polypack: %s\n", what.c_str());
  exit(1);
}

void check(ShearcellStatus s, const ShearcellCell *cell, const char *what)
{
  if (s == SHEARCELL_STATUS_OK) return;
  char text[512] = "";
  size_t written = 0;
  if (cell) shearcell_cell_last_error(cell, text, sizeof text, &written);
  die(std::string(what) + ": " + shearcell_status_string(s) + " " + text);
}

// Steiner volumes of the paper's rounded regular shapes (kernel/src/shape/polyhedron/regular.rs).
double steiner_tetra(double rc, double r)
{
  const double a = rc * sqrt(8.0 / 3.0);
  const double v = a * a * a / (6.0 * sqrt(2.0)), area = sqrt(3.0) * a * a;
  const double m = 0.5 * 6.0 * a * (M_PI - acos(1.0 / 3.0));
  return v + area * r + m * r * r + 4.0 / 3.0 * M_PI * r * r * r;
}
double steiner_octa(double a, double r)
{
  const double v = sqrt(2.0) / 3.0 * a * a * a, area = 2.0 * sqrt(3.0) * a * a;
  const double m = 0.5 * 12.0 * a * (M_PI - acos(-1.0 / 3.0));
  return v + area * r + m * r * r + 4.0 / 3.0 * M_PI * r * r * r;
}
// Core circumradius of the octahedron of the tetrahedron's volume (the kernel's bisection).
double octa_core()
{
  const double target = steiner_tetra(TETRA_CORE, ROUNDING);
  double lo = 0.0, hi = cbrt(target) * 2.0 + ROUNDING;
  for (int k = 0; k < 200; k++) {
    const double mid = 0.5 * (lo + hi);
    (steiner_octa(mid, ROUNDING) < target ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi) / sqrt(2.0);
}

struct Rng {    // splitmix64
  uint64_t s;
  double uniform()
  {
    uint64_t z = (s += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    z ^= z >> 31;
    return (z >> 11) * (1.0 / 9007199254740992.0);
  }
};

struct Particle {
  int kind;
  double x[3], q[4];    // q = {x, y, z, w}
};

struct Packing {
  std::map<std::string, double> header;
  std::vector<Particle> particles;
};

void write_packing(const char *path, const Packing &p)
{
  FILE *f = fopen(path, "w");
  if (!f) die(std::string("cannot write ") + path);
  fprintf(f, "# shearcell poly1000 packing (hosts/lammps/polypack.cpp): key value lines, then\n"
             "# kind x y z qx qy qz qw per particle (kind 0 tetrahedron, 1 octahedron), SI units\n");
  for (const auto &kv : p.header) fprintf(f, "%s %.17g\n", kv.first.c_str(), kv.second);
  fprintf(f, "particles %zu\n", p.particles.size());
  for (const auto &q : p.particles)
    fprintf(f, "%d %.17g %.17g %.17g %.17g %.17g %.17g %.17g\n", q.kind, q.x[0], q.x[1], q.x[2],
            q.q[0], q.q[1], q.q[2], q.q[3]);
  fclose(f);
}

Packing read_packing(const char *path)
{
  FILE *f = fopen(path, "r");
  if (!f) die(std::string("cannot read ") + path);
  Packing p;
  char line[1024];
  size_t n = 0;
  while (fgets(line, sizeof line, f)) {
    if (line[0] == '#') continue;
    char key[128];
    double value;
    if (sscanf(line, "%127s %lf", key, &value) != 2) die("bad header line: " + std::string(line));
    if (strcmp(key, "particles") == 0) {
      n = (size_t) value;
      break;
    }
    p.header[key] = value;
  }
  for (size_t k = 0; k < n; k++) {
    Particle q;
    if (!fgets(line, sizeof line, f) ||
        sscanf(line, "%d %lf %lf %lf %lf %lf %lf %lf", &q.kind, &q.x[0], &q.x[1], &q.x[2], &q.q[0],
               &q.q[1], &q.q[2], &q.q[3]) != 8)
      die("bad particle line " + std::to_string(k));
    p.particles.push_back(q);
  }
  fclose(f);
  return p;
}

double get(const Packing &p, const char *key)
{
  auto it = p.header.find(key);
  if (it == p.header.end()) die(std::string("packing has no ") + key);
  return it->second;
}

// A cell of the scene: x periodic (length L), walls y = 0, L and z = bottom, top; paper law.
ShearcellCell *make_cell(double length, double bottom, double top, uint32_t *ids)
{
  ShearcellCellDef def = shearcell_cell_def_default();
  def.length_x = def.length_y = length;
  def.bottom_z = bottom;
  def.top_z = top;
  def.law = shearcell_contact_law_paper();
  // The paper sample's skin: 0.125 of the volume-equivalent diameter.
  const double v = steiner_tetra(TETRA_CORE, ROUNDING);
  def.skin = 0.125 * 2.0 * cbrt(3.0 * v / (4.0 * M_PI));
  def.time_step = 0.0;
  def.side_walls = 1;
  def.manifold = SHEARCELL_MANIFOLD_MULTI_POINT;
  ShearcellCapacity cap;
  check(shearcell_capacity_mixed(PARTICLES, &cap), nullptr, "capacity_mixed");
  ShearcellCell *cell = nullptr;
  ShearcellMessage message;
  if (shearcell_cell_create(&def, &cap, &cell, &message) != SHEARCELL_STATUS_OK)
    die(std::string("cell_create: ") + message.text);
  check(shearcell_cell_add_regular_shape(cell, SHEARCELL_SHAPE_KIND_TETRAHEDRON, TETRA_CORE,
                                         ROUNDING, &ids[0]),
        cell, "add tetrahedron");
  check(shearcell_cell_add_regular_shape(cell, SHEARCELL_SHAPE_KIND_OCTAHEDRON, octa_core(),
                                         ROUNDING, &ids[1]),
        cell, "add octahedron");
  return cell;
}

void add_particles(ShearcellCell *cell, const uint32_t *ids, const std::vector<Particle> &ps)
{
  for (const auto &q : ps) {
    ShearcellPolyhedronDef d = shearcell_polyhedron_def_default();
    d.shape = ids[q.kind];
    memcpy(d.position, q.x, sizeof d.position);
    memcpy(d.orientation, q.q, sizeof d.orientation);
    d.density = DENSITY;
    size_t index;
    check(shearcell_cell_add_polyhedron(cell, &d, &index), cell, "add_polyhedron");
  }
}

double cpu_seconds()
{
  struct rusage u;
  getrusage(RUSAGE_SELF, &u);
  return u.ru_utime.tv_sec + 1e-6 * u.ru_utime.tv_usec;
}

// ---- make: random placement (no overlap, by the per-pair API), then the dense protocol.
int make(const char *path, uint64_t seed)
{
  const double length = 0.085 * cbrt(PARTICLES / 5000.0);    // the paper's cell, scaled
  const double volume = steiner_tetra(TETRA_CORE, ROUNDING);
  const double column = PARTICLES * volume / (0.2 * length * length);    // solid fraction 0.2
  ShearcellPairShape *shapes[2];
  ShearcellMessage message;
  check(shearcell_pair_shape_create_regular(SHEARCELL_SHAPE_KIND_TETRAHEDRON, TETRA_CORE, ROUNDING,
                                            &shapes[0], &message), nullptr, "shape tetra");
  check(shearcell_pair_shape_create_regular(SHEARCELL_SHAPE_KIND_OCTAHEDRON, octa_core(), ROUNDING,
                                            &shapes[1], &message), nullptr, "shape octa");
  double reach[2];
  for (int k = 0; k < 2; k++) {
    ShearcellShapeInfo info;
    check(shearcell_pair_shape_info(shapes[k], &info), nullptr, "shape_info");
    reach[k] = info.bounding_radius;
  }
  const ShearcellContactLaw law = shearcell_contact_law_paper();
  ShearcellPairParams *params = nullptr;
  check(shearcell_pair_params_create(&law, 1e-6, SHEARCELL_MANIFOLD_MULTI_POINT, 1, &params,
                                     &message), nullptr, "params");
  Rng rng{seed};
  std::vector<int> kinds(PARTICLES);
  for (size_t k = 0; k < PARTICLES; k++) kinds[k] = k < PARTICLES / 2 ? 0 : 1;
  for (size_t k = PARTICLES - 1; k > 0; k--) std::swap(kinds[k], kinds[(size_t) (rng.uniform() * (k + 1))]);
  std::vector<Particle> placed;
  auto body = [](const Particle &p) {
    ShearcellPairBody b;
    memset(&b, 0, sizeof b);
    memcpy(b.position, p.x, sizeof b.position);
    memcpy(b.orientation, p.q, sizeof b.orientation);
    b.radius = 1.0;
    b.mass = 1.0;
    b.inertia[0] = b.inertia[1] = b.inertia[2] = 1.0;
    return b;
  };
  size_t attempts = 0;
  for (size_t k = 0; k < PARTICLES; k++) {
    const int kind = kinds[k];
    for (;;) {
      if (++attempts > 10000000) die("placement failed");
      Particle p;
      p.kind = kind;
      const double r = reach[kind];
      p.x[0] = rng.uniform() * length;
      p.x[1] = r + rng.uniform() * (length - 2 * r);
      p.x[2] = r + rng.uniform() * (column - 2 * r);
      // A uniform random rotation (Shoemake).
      const double u1 = rng.uniform(), u2 = 2 * M_PI * rng.uniform(), u3 = 2 * M_PI * rng.uniform();
      p.q[0] = sqrt(1 - u1) * sin(u2);
      p.q[1] = sqrt(1 - u1) * cos(u2);
      p.q[2] = sqrt(u1) * sin(u3);
      p.q[3] = sqrt(u1) * cos(u3);
      bool free = true;
      const ShearcellPairBody a = body(p);
      for (const auto &o : placed) {
        double d[3];
        for (int c = 0; c < 3; c++) d[c] = o.x[c] - p.x[c];
        d[0] -= length * std::round(d[0] / length);    // periodic x: the nearest image
        const double rr = reach[kind] + reach[o.kind];
        if (d[0] * d[0] + d[1] * d[1] + d[2] * d[2] >= rr * rr) continue;
        Particle image = o;
        image.x[0] = p.x[0] + d[0];
        const ShearcellPairBody b = body(image);
        ShearcellShapeHistory h;
        memset(&h, 0, sizeof h);
        ShearcellPairForce out;
        check(shearcell_pair_shape_pair(params, &a, shapes[kind], &b, shapes[o.kind], &h, 0, &out),
              nullptr, "shape_pair");
        if (out.points > 0) {
          free = false;
          break;
        }
      }
      if (free) {
        placed.push_back(p);
        break;
      }
    }
  }
  shearcell_pair_params_destroy(params);
  shearcell_pair_shape_destroy(shapes[0]);
  shearcell_pair_shape_destroy(shapes[1]);
  fprintf(stderr, "placed %zu particles in a %.4g m column (%zu attempts)\n", placed.size(), column,
          attempts);

  uint32_t ids[2];
  ShearcellCell *cell = make_cell(length, 0.0, column, ids);
  add_particles(cell, ids, placed);
  ShearcellCellInfo info;
  check(shearcell_cell_info(cell, &info), cell, "info");
  const double dt = DT_FRACTION * info.contact_time;
  check(shearcell_cell_set_time_step(cell, dt), cell, "set_time_step");
  // The paper's dense protocol on a short clock: the approach at 0.5 m/s, frictionless
  // compression at 15 kPa to 0.45 s, then friction on at 5 kPa, shear would start at 0.6 s.
  ShearcellSampleDef sample;
  ShearcellProtocol protocol;
  check(shearcell_sample_def_default(SHEARCELL_SCENARIO_MIX_DENSE, &sample), nullptr, "sample");
  check(shearcell_protocol_default(&sample, &protocol), nullptr, "protocol");
  protocol.approach_velocity = 0.5;
  protocol.load_change_time = protocol.friction_start_time = 0.45;
  protocol.shear_start_time = 0.6;
  check(shearcell_cell_protocol_start(cell, &protocol), cell, "protocol_start");
  const double t_end = protocol.shear_start_time;
  const double cpu0 = cpu_seconds();
  for (;;) {
    check(shearcell_cell_info(cell, &info), cell, "info");
    if (info.time >= t_end - 0.5 * dt) break;
    size_t done = 0;
    check(shearcell_cell_protocol_step(cell, 2000, &done), cell, "protocol_step");
    ShearcellMeasurement m;
    check(shearcell_cell_measure_cell(cell, &m), cell, "measure");
    check(shearcell_cell_info(cell, &info), cell, "info");
    fprintf(stderr, "t %.4f s  gap %.5f m  solid fraction %.4f  sigma_zz %.1f Pa  KE %.3e J  cpu %.0f s\n",
            info.time, info.gap, m.solid_fraction_cell, m.stress[8], m.kinetic_energy,
            cpu_seconds() - cpu0);
  }
  std::vector<double> pos(3 * PARTICLES), quat(4 * PARTICLES);
  size_t count = PARTICLES;
  check(shearcell_cell_positions(cell, pos.data(), &count), cell, "positions");
  count = PARTICLES;
  check(shearcell_cell_orientations(cell, quat.data(), &count), cell, "orientations");
  std::vector<uint32_t> sid(PARTICLES);
  count = PARTICLES;
  check(shearcell_cell_shape_ids(cell, sid.data(), &count), cell, "shape_ids");
  Packing out;
  out.header["seed"] = (double) seed;
  out.header["length_x"] = length;
  out.header["length_y"] = length;
  out.header["bottom_z"] = info.bottom_z;
  out.header["top_z"] = info.top_z;
  out.header["time_step"] = dt;
  out.header["density"] = DENSITY;
  out.header["rounding"] = ROUNDING;
  out.header["tetra_core_circumradius"] = TETRA_CORE;
  out.header["octa_core_circumradius"] = octa_core();
  for (size_t k = 0; k < PARTICLES; k++) {
    Particle p;
    p.kind = sid[k] == ids[0] ? 0 : 1;
    memcpy(p.x, &pos[3 * k], sizeof p.x);
    memcpy(p.q, &quat[4 * k], sizeof p.q);
    out.particles.push_back(p);
  }
  write_packing(path, out);
  shearcell_cell_destroy(cell);
  return 0;
}

// ---- data: the LAMMPS data file (atom_style body rounded/polyhedron 1 6).
// mm: the same data in millimetres, grams and milliseconds (LAMMPS units lj): lengths x1000,
// masses x1000, inertia x1e9, time x1000; velocities (mm/ms), forces (g mm/ms^2 = N) and
// dashpot coefficients (N ms/mm = N s/m) keep their SI numbers, stiffness is N/mm.
int data(const char *packing_path, const char *data_path, bool mm)
{
  const Packing p = read_packing(packing_path);
  const double L = mm ? 1e3 : 1.0, M = mm ? 1e3 : 1.0, I = mm ? 1e9 : 1.0, T = mm ? 1e3 : 1.0;
  const double length = get(p, "length_x"), bottom = get(p, "bottom_z"), top = get(p, "top_z");
  uint32_t ids[2];
  ShearcellCell *cell = make_cell(length, bottom, top, ids);
  struct Kind {
    std::vector<double> v;    // core vertices in the cell's body frame
    std::vector<std::pair<int, int>> edges;
    std::vector<std::vector<int>> faces;
    double mass, inertia;
  } kinds[2];
  for (int k = 0; k < 2; k++) {
    ShearcellShapeInfo info;
    check(shearcell_cell_shape_info(cell, ids[k], &info), cell, "shape_info");
    size_t n = info.vertex_count;
    kinds[k].v.resize(3 * n);
    check(shearcell_cell_shape_vertices(cell, ids[k], kinds[k].v.data(), &n), cell, "vertices");
    // Edges: the shortest vertex pairs; faces: vertex triples joined by three edges. Exact for
    // the regular tetrahedron and octahedron (all faces triangles), which is all this writes.
    auto dist = [&](int a, int b) {
      double s = 0;
      for (int c = 0; c < 3; c++) s += pow(kinds[k].v[3 * a + c] - kinds[k].v[3 * b + c], 2);
      return sqrt(s);
    };
    double shortest = 1e300;
    for (size_t a = 0; a < n; a++)
      for (size_t b = a + 1; b < n; b++) shortest = std::min(shortest, dist(a, b));
    std::vector<std::vector<int>> adj(n, std::vector<int>(n, 0));
    for (size_t a = 0; a < n; a++)
      for (size_t b = a + 1; b < n; b++)
        if (dist(a, b) < 1.001 * shortest) {
          kinds[k].edges.push_back({(int) a, (int) b});
          adj[a][b] = adj[b][a] = 1;
        }
    for (size_t a = 0; a < n; a++)
      for (size_t b = a + 1; b < n; b++)
        for (size_t c = b + 1; c < n; c++)
          if (adj[a][b] && adj[b][c] && adj[a][c]) kinds[k].faces.push_back({(int) a, (int) b, (int) c});
    if (n - kinds[k].edges.size() + kinds[k].faces.size() != 2) die("not a triangle-faced polyhedron");
    kinds[k].mass = DENSITY * info.volume;
    // The regular shapes' inertia is isotropic: the three computed moments agree to rounding;
    // their mean is written as an exactly isotropic tensor.
    const double *u = info.unit_principal_inertia;
    kinds[k].inertia = DENSITY * (u[0] + u[1] + u[2]) / 3.0;
    fprintf(stderr, "kind %d: %zu vertices, %zu edges, %zu faces, mass %.6e kg, I %.6e kg m^2 "
                    "(moments spread %.1e relative), bounding radius %.6e m\n",
            k, n, kinds[k].edges.size(), kinds[k].faces.size(), kinds[k].mass, kinds[k].inertia,
            (std::max(u[0], std::max(u[1], u[2])) - std::min(u[0], std::min(u[1], u[2]))) / u[0],
            info.bounding_radius);
  }
  shearcell_cell_destroy(cell);

  FILE *f = fopen(data_path, "w");
  if (!f) die(std::string("cannot write ") + data_path);
  const size_t n = p.particles.size();
  fprintf(f, "LAMMPS data file: poly1000 (hosts/lammps/polypack.cpp data), body rounded/polyhedron, %s\n\n",
          mm ? "mm g ms (units lj)" : "SI");
  fprintf(f, "%zu atoms\n%zu bodies\n2 atom types\n\n", n, n);
  fprintf(f, "0 %.17g xlo xhi\n0 %.17g ylo yhi\n%.17g %.17g zlo zhi\n\nAtoms # body\n\n",
          L * length, L * get(p, "length_y"), L * bottom, L * top);
  for (size_t i = 0; i < n; i++) {
    const Particle &q = p.particles[i];
    fprintf(f, "%zu %d 1 %.17g %.17g %.17g %.17g\n", i + 1, q.kind + 1, M * kinds[q.kind].mass,
            L * q.x[0], L * q.x[1], L * q.x[2]);
  }
  fprintf(f, "\nBodies\n\n");
  for (size_t i = 0; i < n; i++) {
    const Particle &q = p.particles[i];
    const Kind &k = kinds[q.kind];
    const size_t nv = k.v.size() / 3, ne = k.edges.size(), nf = k.faces.size();
    fprintf(f, "%zu 3 %zu\n%zu %zu %zu\n", i + 1, 6 + 3 * nv + 2 * ne + 4 * nf + 1, nv, ne, nf);
    fprintf(f, "%.17g %.17g %.17g 0 0 0\n", I * k.inertia, I * k.inertia, I * k.inertia);
    // The rotation body -> world of quaternion {x, y, z, w}.
    const double x = q.q[0], y = q.q[1], z = q.q[2], w = q.q[3];
    const double r[3][3] = {{1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)},
                            {2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)},
                            {2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)}};
    for (size_t a = 0; a < nv; a++) {
      const double *b = &k.v[3 * a];
      for (int c = 0; c < 3; c++)
        fprintf(f, "%.17g%s", L * (r[c][0] * b[0] + r[c][1] * b[1] + r[c][2] * b[2]),
                c < 2 ? " " : "\n");
    }
    for (const auto &e : k.edges) fprintf(f, "%d %d\n", e.first, e.second);
    for (const auto &fc : k.faces) fprintf(f, "%d %d %d -1\n", fc[0], fc[1], fc[2]);
    fprintf(f, "%.17g\n", L * 2.0 * get(p, "rounding"));    // LAMMPS reads a rounded *diameter*
  }
  fclose(f);
  // The scene's numbers for the deck.
  const std::string inc = std::string(data_path) + ".in";
  FILE *g = fopen(inc.c_str(), "w");
  if (!g) die("cannot write " + inc);
  const double gap = top - bottom;
  // String variables with every digit: LAMMPS substitutes them verbatim (an equal-style
  // variable would come out of ${...} with 15 digits), so the deck's walls, time step and wall
  // speed are the cell's doubles, and polycheck reads the same.
  fprintf(g, "# written by polypack data: the poly1000 scene's numbers\n");
  fprintf(g, "variable LENGTH_UNIT string %s\n", mm ? "mm" : "m");
  fprintf(g, "variable LX string %.17g\nvariable LY string %.17g\n", L * length,
          L * get(p, "length_y"));
  fprintf(g, "variable ZB string %.17g\nvariable ZT string %.17g\n", L * bottom, L * top);
  fprintf(g, "variable DT string %.17g\nvariable VW string %.17g\n", T * get(p, "time_step"),
          L / T * (0.5 * SHEAR_RATE * gap));
  fprintf(g, "variable MASS string %.17g\n", M * kinds[0].mass);
  fclose(g);
  return 0;
}

// ---- bench: the scene in the cell, timed.
int bench(const char *packing_path, size_t steps)
{
  const Packing p = read_packing(packing_path);
  const double length = get(p, "length_x"), bottom = get(p, "bottom_z"), top = get(p, "top_z");
  uint32_t ids[2];
  ShearcellCell *cell = make_cell(length, bottom, top, ids);
  add_particles(cell, ids, p.particles);
  check(shearcell_cell_set_time_step(cell, get(p, "time_step")), cell, "set_time_step");
  const double vw = 0.5 * SHEAR_RATE * (top - bottom);
  check(shearcell_cell_set_wall_velocity(cell, SHEARCELL_WALL_BOTTOM, ShearcellVec3{vw, 0, 0}), cell, "wall");
  check(shearcell_cell_set_wall_velocity(cell, SHEARCELL_WALL_TOP, ShearcellVec3{-vw, 0, 0}), cell, "wall");
  const double cpu0 = cpu_seconds();
  size_t done = 0;
  check(shearcell_cell_step(cell, steps, &done), cell, "step");
  const double cpu = cpu_seconds() - cpu0;
  size_t contacts = 0;
  check(shearcell_cell_contacts(cell, nullptr, &contacts), cell, "contacts");
  std::vector<ShearcellContact> list(contacts);
  check(shearcell_cell_contacts(cell, list.data(), &contacts), cell, "contacts");
  // Touching pairs (particle-particle, a multi-point contact counted once).
  std::map<std::pair<size_t, size_t>, int> pairs;
  size_t wall_points = 0;
  for (const auto &c : list) {
    if (c.wall != SHEARCELL_NO_WALL) wall_points++;
    else pairs[{c.particle, c.other}]++;
  }
  ShearcellWallState wt, wb;
  check(shearcell_cell_wall_state(cell, SHEARCELL_WALL_TOP, &wt), cell, "wall_state");
  check(shearcell_cell_wall_state(cell, SHEARCELL_WALL_BOTTOM, &wb), cell, "wall_state");
  const double area = length * get(p, "length_y");
  printf("RESULT cell steps=%zu particles=%zu cpu=%.3f particle_steps_per_cpu_s=%.4g "
         "contacts=%.4f points=%.4f sigtop=%.2f sigbot=%.2f\n",
         done, p.particles.size(), cpu, p.particles.size() * (double) done / cpu,
         2.0 * pairs.size() / p.particles.size(), (double) (list.size() - wall_points) / pairs.size(),
         wt.force[2] / area, -wb.force[2] / area);
  shearcell_cell_destroy(cell);
  return 0;
}

// ---- forces: the cell's forces on the packing at rest (zero history), per particle, summed
// from its contact list (which the cell evaluates at the current state). The list exists once
// the cell has stepped: one step of 1e-20 s builds it and leaves the state at rest to within
// 1e-17 relative (velocities ~ a dt, displacements ~ a dt^2 / 2).
// "id fx fy fz tqx tqy tqz" in a LAMMPS dump's layout (one frame, step 0), to compare with a
// LAMMPS run's setup forces (compare.py).
int forces(const char *packing_path, const char *out_path)
{
  const Packing p = read_packing(packing_path);
  const double length = get(p, "length_x"), bottom = get(p, "bottom_z"), top = get(p, "top_z");
  uint32_t ids[2];
  ShearcellCell *cell = make_cell(length, bottom, top, ids);
  add_particles(cell, ids, p.particles);
  check(shearcell_cell_set_time_step(cell, 1e-20), cell, "set_time_step");
  const size_t n = p.particles.size();
  std::vector<double> before(3 * n);
  size_t count = n;
  check(shearcell_cell_positions(cell, before.data(), &count), cell, "positions");
  size_t done = 0;
  check(shearcell_cell_step(cell, 1, &done), cell, "step");
  size_t contacts = 0;
  check(shearcell_cell_contacts(cell, nullptr, &contacts), cell, "contacts");
  std::vector<ShearcellContact> list(contacts);
  check(shearcell_cell_contacts(cell, list.data(), &contacts), cell, "contacts");
  fprintf(stderr, "the cell's %zu contact points\n", contacts);
  std::vector<double> f(3 * n, 0.0), t(3 * n, 0.0);
  auto add = [&](size_t i, const double *point, const double *force) {
    double r[3];
    for (int c = 0; c < 3; c++) r[c] = point[c] - before[3 * i + c];
    r[0] -= length * std::round(r[0] / length);
    const double tau[3] = {r[1] * force[2] - r[2] * force[1], r[2] * force[0] - r[0] * force[2],
                           r[0] * force[1] - r[1] * force[0]};
    for (int c = 0; c < 3; c++) {
      f[3 * i + c] += force[c];
      t[3 * i + c] += tau[c];
    }
  };
  for (const auto &c : list) {
    double force[3];
    for (int k = 0; k < 3; k++) force[k] = c.normal[k] * c.normal_force + c.tangential_force[k];
    add(c.particle, c.point, force);
    if (c.wall == SHEARCELL_NO_WALL) {
      const double minus[3] = {-force[0], -force[1], -force[2]};
      add(c.other, c.point, minus);
    }
  }
  FILE *o = fopen(out_path, "w");
  if (!o) die(std::string("cannot write ") + out_path);
  fprintf(o, "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n%zu\nITEM: ATOMS id fx fy fz tqx tqy tqz\n", n);
  for (size_t i = 0; i < n; i++)
    fprintf(o, "%zu %.17g %.17g %.17g %.17g %.17g %.17g\n", i + 1, f[3 * i], f[3 * i + 1],
            f[3 * i + 2], t[3 * i], t[3 * i + 1], t[3 * i + 2]);
  fclose(o);
  shearcell_cell_destroy(cell);
  return 0;
}

// ---- perturb: the scene's own sensitivity. The bench scene twice in the cell, the second
// with particle 500 moved by DX (m) along x; every 10 steps, the largest distance between the
// two runs' positions.
int perturb(const char *packing_path, size_t steps, double dx)
{
  const Packing p = read_packing(packing_path);
  const double length = get(p, "length_x"), bottom = get(p, "bottom_z"), top = get(p, "top_z");
  const size_t n = p.particles.size();
  ShearcellCell *cells[2];
  for (int run = 0; run < 2; run++) {
    uint32_t ids[2];
    cells[run] = make_cell(length, bottom, top, ids);
    std::vector<Particle> ps = p.particles;
    if (run == 1) ps.at(499).x[0] += dx;
    add_particles(cells[run], ids, ps);
    check(shearcell_cell_set_time_step(cells[run], get(p, "time_step")), cells[run], "set_time_step");
    const double vw = 0.5 * SHEAR_RATE * (top - bottom);
    check(shearcell_cell_set_wall_velocity(cells[run], SHEARCELL_WALL_BOTTOM, ShearcellVec3{vw, 0, 0}),
          cells[run], "wall");
    check(shearcell_cell_set_wall_velocity(cells[run], SHEARCELL_WALL_TOP, ShearcellVec3{-vw, 0, 0}),
          cells[run], "wall");
  }
  std::vector<double> a(3 * n), b(3 * n);
  for (size_t done = 0; done < steps; done += 10) {
    for (int run = 0; run < 2; run++) {
      size_t d = 0, count = n;
      check(shearcell_cell_step(cells[run], 10, &d), cells[run], "step");
      check(shearcell_cell_positions(cells[run], run ? b.data() : a.data(), &count), cells[run],
            "positions");
    }
    double worst = 0.0;
    size_t at = 0;
    for (size_t i = 0; i < n; i++) {
      double e[3];
      for (int c = 0; c < 3; c++) e[c] = a[3 * i + c] - b[3 * i + c];
      e[0] -= length * std::round(e[0] / length);
      const double r = sqrt(e[0] * e[0] + e[1] * e[1] + e[2] * e[2]);
      if (r > worst) {
        worst = r;
        at = i + 1;
      }
    }
    printf("step %zu: largest position difference %.3e m (particle %zu)\n", done + 10, worst, at);
  }
  shearcell_cell_destroy(cells[0]);
  shearcell_cell_destroy(cells[1]);
  return 0;
}

}    // namespace

int main(int argc, char **argv)
{
  if (argc >= 3 && strcmp(argv[1], "make") == 0)
    return make(argv[2], argc > 3 ? strtoull(argv[3], nullptr, 10) : 1);
  if ((argc == 4 || (argc == 5 && strcmp(argv[4], "mm") == 0)) && strcmp(argv[1], "data") == 0)
    return data(argv[2], argv[3], argc == 5);
  if (argc == 4 && strcmp(argv[1], "bench") == 0) return bench(argv[2], strtoul(argv[3], nullptr, 10));
  if (argc == 4 && strcmp(argv[1], "forces") == 0) return forces(argv[2], argv[3]);
  if (argc == 5 && strcmp(argv[1], "perturb") == 0)
    return perturb(argv[2], strtoul(argv[3], nullptr, 10), strtod(argv[4], nullptr));
  fprintf(stderr, "usage: polypack make PACKING [seed] | data PACKING DATAFILE [mm] | bench PACKING STEPS"
                  " | forces PACKING DUMP | perturb PACKING STEPS DX\n");
  return 2;
}
