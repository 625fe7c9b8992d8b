// SPDX-License-Identifier: MIT OR Apache-2.0
// polycheck: the per-atom forces and torques of a LAMMPS run of in.poly1000 with
// pair_style shearcell and fix wall/shearcell, evaluated again directly through shearcell's
// per-pair C API (no LAMMPS in here), step after step with its own histories.
//
//   polycheck DATAFILE DUMP TOLERANCE
//
// DATAFILE is polypack's data file (DATAFILE.in beside it: box, walls, time step); DUMP the
// run's per-atom dump of every step from 0 (in.poly1000 -var every 1): id x y z vx vy vz
// quatw quati quatj quatk angmomx angmomy angmomz fx fy fz tqx tqy tqz, %.17g.
//
// The velocities at the force evaluation of step k are LAMMPS's half-step ones, rebuilt
// exactly as fix nve/body makes them: v = v_(k-1) + (dt/2 / m) f_(k-1), L likewise (the dump
// of step k-1 holds the full-step values and the forces). The body-frame vertices are the
// data file's vertex displacements turned by the inverse of the step-0 quaternion (LAMMPS's
// body frame; the identity for the isotropic tensors polypack writes). Every pair within the
// bounding radii is evaluated with the smaller ID as A, B at the periodic image next to A.
// A pair across the periodic x boundary is evaluated twice, once in each atom's frame (the
// frame its owner sees in LAMMPS: the other atom as a ghost image), each with its history,
// as LAMMPS's newton-off lists do; the four walls as fix wall/shearcell.
// Prints the largest difference over all frames, relative to each frame's largest force
// (torque) magnitude, and exits 1 if it exceeds TOLERANCE.
#include "shearcell.h"
#include "shearcell_lammps_body.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

using namespace shearcell_lammps;

namespace {

[[noreturn]] void die(const std::string &what)
{
  fprintf(stderr, "polycheck: %s\n", what.c_str());
  exit(2);
}

struct Body {
  int type;
  double mass;
  std::vector<double> d;    // vertex displacements in the data file (space frame at step 0)
  double inertia[3];
  double rounding;
  double radius;            // LAMMPS's: enclosing + rounding
};

struct Atom {
  double x[3], v[3], q[4], L[3], f[3], t[3];
};

struct Frame {
  long step;
  std::vector<Atom> atoms;    // by id - 1
};

std::map<std::string, double> read_in(const std::string &path)
{
  std::ifstream in(path);
  if (!in) die("cannot read " + path);
  std::map<std::string, double> out;
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream s(line);
    std::string word, name, style;
    double value;
    if (s >> word >> name >> style >> value && word == "variable") out[name] = value;
  }
  return out;
}

std::vector<Body> read_data(const std::string &path, double box[3][2])
{
  std::ifstream in(path);
  if (!in) die("cannot read " + path);
  std::string line;
  std::vector<Body> bodies;
  size_t natoms = 0;
  while (std::getline(in, line)) {
    std::istringstream s(line);
    double a, b;
    std::string w1, w2;
    if (line.find(" atoms") != std::string::npos && (s >> natoms)) {
      bodies.resize(natoms);
    } else if (line.find("xlo xhi") != std::string::npos && (s >> a >> b)) {
      box[0][0] = a; box[0][1] = b;
    } else if (line.find("ylo yhi") != std::string::npos && (s >> a >> b)) {
      box[1][0] = a; box[1][1] = b;
    } else if (line.find("zlo zhi") != std::string::npos && (s >> a >> b)) {
      box[2][0] = a; box[2][1] = b;
    } else if (line.compare(0, 5, "Atoms") == 0) {
      for (size_t k = 0; k < natoms;) {
        if (!std::getline(in, line)) die("short Atoms section");
        std::istringstream r(line);
        size_t id;
        int type, flag;
        double m, x, y, z;
        if (!(r >> id >> type >> flag >> m >> x >> y >> z)) continue;
        bodies.at(id - 1).type = type;
        bodies.at(id - 1).mass = m;
        k++;
      }
    } else if (line.compare(0, 6, "Bodies") == 0) {
      // Tokens: id ninteger ndouble, the integers, the doubles.
      for (size_t k = 0; k < natoms; k++) {
        size_t id;
        int ni, nd;
        if (!(in >> id >> ni >> nd) || ni != 3) die("bad Bodies entry");
        int nv, ne, nf;
        in >> nv >> ne >> nf;
        std::vector<double> dv(nd);
        for (int m = 0; m < nd; m++)
          if (!(in >> dv[m])) die("short Bodies entry");
        Body &b = bodies.at(id - 1);
        // LAMMPS diagonalises the tensor; polycheck takes the isotropic diagonal one only,
        // whose principal moments are the diagonal itself.
        if (dv[3] != 0.0 || dv[4] != 0.0 || dv[5] != 0.0 || dv[0] != dv[1] || dv[1] != dv[2])
          die("body " + std::to_string(id) + ": polycheck needs an isotropic diagonal inertia");
        for (int c = 0; c < 3; c++) b.inertia[c] = dv[c];
        b.d.assign(dv.begin() + 6, dv.begin() + 6 + 3 * nv);
        b.rounding = 0.5 * dv[nd - 1];
        double erad2 = 0.0;
        for (int v = 0; v < nv; v++) {
          const double *p = &b.d[3 * v];
          erad2 = std::max(erad2, p[0] * p[0] + p[1] * p[1] + p[2] * p[2]);
        }
        b.radius = nv == 1 ? b.rounding : std::sqrt(erad2) + b.rounding;
      }
    }
  }
  if (bodies.empty()) die("no atoms in " + path);
  return bodies;
}

std::vector<Frame> read_dump(const std::string &path, size_t natoms)
{
  FILE *f = fopen(path.c_str(), "r");
  if (!f) die("cannot read " + path);
  std::vector<Frame> frames;
  char line[4096];
  while (fgets(line, sizeof line, f)) {
    if (strncmp(line, "ITEM: TIMESTEP", 14) != 0) continue;
    Frame fr;
    if (!fgets(line, sizeof line, f)) break;
    fr.step = atol(line);
    size_t n = 0;
    while (fgets(line, sizeof line, f)) {
      if (strncmp(line, "ITEM: NUMBER OF ATOMS", 21) == 0) {
        if (!fgets(line, sizeof line, f)) die("truncated dump");
        n = strtoul(line, nullptr, 10);
      }
      if (strncmp(line, "ITEM: ATOMS", 11) == 0) break;
    }
    if (n != natoms) die("dump and data file have different atom counts");
    fr.atoms.resize(n);
    for (size_t k = 0; k < n; k++) {
      if (!fgets(line, sizeof line, f)) die("truncated dump");
      char *p = line;
      const size_t id = strtoul(p, &p, 10);
      Atom &a = fr.atoms.at(id - 1);
      double *dst[] = {a.x, a.v, a.q, a.L, a.f, a.t};
      const int len[] = {3, 3, 4, 3, 3, 3};
      for (int g = 0; g < 6; g++)
        for (int c = 0; c < len[g]; c++) dst[g][c] = strtod(p, &p);
    }
    frames.push_back(fr);
  }
  fclose(f);
  return frames;
}

double norm(const double *v) { return std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]); }

void check(ShearcellStatus s, const char *what)
{
  if (s != SHEARCELL_STATUS_OK) die(std::string(what) + ": " + shearcell_status_string(s));
}

}    // namespace

int main(int argc, char **argv)
{
  if (argc != 4) die("usage: polycheck DATAFILE DUMP TOLERANCE");
  const double tolerance = strtod(argv[3], nullptr);
  double box[3][2] = {{0, 0}, {0, 0}, {0, 0}};
  const std::vector<Body> bodies = read_data(argv[1], box);
  std::map<std::string, double> scene = read_in(std::string(argv[1]) + ".in");
  for (const char *k : {"LY", "ZB", "ZT", "DT", "VW"})
    if (!scene.count(k)) die(std::string("no ") + k + " in the data file's .in");
  const size_t n = bodies.size();
  const std::vector<Frame> frames = read_dump(argv[2], n);
  if (frames.size() < 2) die("the dump needs at least two frames");
  for (size_t k = 0; k < frames.size(); k++)
    if (frames[k].step != (long) k) die("the dump must hold every step from 0");
  const double lx = box[0][1] - box[0][0];
  const double dtf = 0.5 * scene["DT"];

  // The law of in.poly1000's pair_coeff: Table 1 (ContactLaw::PAPER), the cell's corrections.
  const ShearcellContactLaw law = shearcell_contact_law_paper();
  ShearcellPairParams *params = nullptr;
  ShearcellMessage message;
  if (shearcell_pair_params_create(&law, scene["DT"], SHEARCELL_MANIFOLD_MULTI_POINT, 1, &params,
                                   &message) != SHEARCELL_STATUS_OK)
    die(std::string("params: ") + message.text);

  // Shapes from the LAMMPS body-frame vertices, one per distinct geometry.
  std::map<std::vector<double>, BodyShape> cache;
  std::vector<const BodyShape *> shape(n);
  for (size_t i = 0; i < n; i++) {
    const Body &b = bodies[i];
    double m[3][3];
    quat_to_matrix(frames[0].atoms[i].q, m);
    std::vector<double> key(b.d.size());
    for (size_t v = 0; v < b.d.size() / 3; v++) transpose_matvec(m, &b.d[3 * v], &key[3 * v]);
    const std::vector<double> coords = key;
    key.push_back(b.rounding);
    auto it = cache.find(key);
    if (it == cache.end()) {
      BodyShape s;
      check(make_body_shape(coords.data(), (int) (coords.size() / 3), b.rounding, s, &message),
            "shape");
      it = cache.emplace(key, s).first;
    }
    shape[i] = &it->second;
  }

  // Walls as in.poly1000: front y = 0, back y = LY, bottom z = ZB (+VW along x), top z = ZT (-VW).
  ShearcellPairWall walls[4];
  memset(walls, 0, sizeof walls);
  const uint32_t ids[4] = {SHEARCELL_WALL_FRONT, SHEARCELL_WALL_BACK, SHEARCELL_WALL_BOTTOM,
                           SHEARCELL_WALL_TOP};
  const int axes[4] = {1, 1, 2, 2};
  const double signs[4] = {1.0, -1.0, 1.0, -1.0};
  const double where[4] = {0.0, scene["LY"], scene["ZB"], scene["ZT"]};
  const double vx[4] = {0.0, 0.0, scene["VW"], -scene["VW"]};
  for (int w = 0; w < 4; w++) {
    walls[w].normal[axes[w]] = signs[w];
    walls[w].offset = signs[w] * where[w];
    walls[w].velocity[0] = walls[w].half_velocity[0] = vx[w];
    walls[w].wall = ids[w];
  }

  // Histories: pairs by (owner, other, image) and walls by (atom, wall).
  std::map<std::vector<long>, ShearcellShapeHistory> pair_history;
  std::vector<ShearcellShapeHistory> wall_history(4 * n);
  memset(wall_history.data(), 0, wall_history.size() * sizeof(ShearcellShapeHistory));

  double offset = 0.0;    // the largest shearcell centre offset |t| in a LAMMPS body frame
  for (const auto &kv : cache) offset = std::max(offset, norm(kv.second.t));

  double worst[2] = {0.0, 0.0};
  long worst_step[2] = {0, 0};
  size_t worst_atom[2] = {0, 0};
  size_t evaluations = 0;
  std::vector<Atom> prev;
  for (size_t k = 0; k < frames.size(); k++) {
    const std::vector<Atom> &now = frames[k].atoms;
    const uint32_t advance = k == 0 ? 0 : 1;
    // The state at the force evaluation.
    std::vector<Atom> s = now;
    if (k > 0)
      for (size_t i = 0; i < n; i++) {
        const double dtfm = dtf / bodies[i].mass;
        for (int c = 0; c < 3; c++) {
          s[i].v[c] = prev[i].v[c] + dtfm * prev[i].f[c];
          s[i].L[c] = prev[i].L[c] + dtf * prev[i].t[c];
        }
      }
    std::vector<double> force(3 * n, 0.0), torque(3 * n, 0.0);
    auto body_at = [&](size_t i, double shift, ShearcellPairBody &b, double *arm) {
      const double x[3] = {shift == 0.0 ? s[i].x[0] : s[i].x[0] + shift, s[i].x[1], s[i].x[2]};
      fill_body(b, *shape[i], x, s[i].v, s[i].L, s[i].q, bodies[i].inertia, bodies[i].mass, arm);
    };
    // One evaluation of the pair (i, j) in the frame where j sits at x_j + shift, adding the
    // forces to i (and to j when `both`).
    auto evaluate = [&](size_t i, size_t j, double shift, bool both, long key) {
      ShearcellPairBody bi, bj;
      double ai[3], aj[3];
      body_at(i, 0.0, bi, ai);
      body_at(j, shift, bj, aj);
      const bool swap = j < i;
      ShearcellShapeHistory &h = pair_history[{(long) std::min(i, j), (long) std::max(i, j), key}];
      ShearcellPairForce out;
      const BodyShape *sa = swap ? shape[j] : shape[i], *sb = swap ? shape[i] : shape[j];
      if (!sa->shape && !sb->shape)
        check(shearcell_pair_sphere_sphere(params, swap ? &bj : &bi, swap ? &bi : &bj,
                                           reinterpret_cast<ShearcellSphereHistory *>(&h), advance,
                                           &out), "sphere_sphere");
      else
        check(shearcell_pair_shape_pair(params, swap ? &bj : &bi, sa->shape, swap ? &bi : &bj,
                                        sb->shape, &h, advance, &out), "shape_pair");
      evaluations++;
      const double sign = swap ? -1.0 : 1.0;
      const double fi[3] = {sign * out.force[0], sign * out.force[1], sign * out.force[2]};
      const double fj[3] = {-fi[0], -fi[1], -fi[2]};
      double ti[3], tj[3];
      torque_about_atom(swap ? out.torque_b : out.torque_a, ai, fi, ti);
      torque_about_atom(swap ? out.torque_a : out.torque_b, aj, fj, tj);
      for (int c = 0; c < 3; c++) {
        force[3 * i + c] += fi[c];
        torque[3 * i + c] += ti[c];
        if (both) {
          force[3 * j + c] += fj[c];
          torque[3 * j + c] += tj[c];
        }
      }
    };
    for (size_t i = 0; i < n; i++)
      for (size_t j = i + 1; j < n; j++) {
        const double reach = bodies[i].radius + bodies[j].radius;
        double d[3];
        for (int c = 0; c < 3; c++) d[c] = s[i].x[c] - s[j].x[c];
        // LAMMPS's ghost of an atom across the periodic boundary sits at x +- L_x.
        double shift = 0.0;
        if (d[0] > 0.5 * lx) shift = lx;
        else if (d[0] < -0.5 * lx) shift = -lx;
        const double dx = s[i].x[0] - (s[j].x[0] + shift);
        // LAMMPS skips a pair out of reach whose history is zero (and keeps it zero).
        if (dx * dx + d[1] * d[1] + d[2] * d[2] >= reach * reach) {
          bool kept = false;
          for (long key = 0; key < 3; key++) {
            auto a = pair_history.find({(long) i, (long) j, key});
            if (a == pair_history.end()) continue;
            for (double x : a->second.words) kept = kept || x != 0.0;
          }
          if (!kept) continue;
        }
        if (shift == 0.0) {
          evaluate(i, j, 0.0, true, 0);
        } else {
          evaluate(i, j, shift, false, 1);     // i's frame: j is a ghost image
          evaluate(j, i, -shift, false, 2);    // j's frame: i is a ghost image
        }
      }
    for (size_t i = 0; i < n; i++)
      for (int w = 0; w < 4; w++) {
        ShearcellShapeHistory &h = wall_history[4 * i + w];
        const double distance = walls[w].normal[axes[w]] * s[i].x[axes[w]] - walls[w].offset;
        bool zero = true;
        for (double x : h.words) zero = zero && x == 0.0;
        if (distance >= bodies[i].radius && zero) continue;
        ShearcellPairBody b;
        double arm[3];
        body_at(i, 0.0, b, arm);
        ShearcellPairForce out;
        if (shape[i]->shape)
          check(shearcell_pair_shape_wall(params, &b, shape[i]->shape, &walls[w], &h, advance, &out),
                "shape_wall");
        else
          check(shearcell_pair_sphere_wall(params, &b, &walls[w],
                                           reinterpret_cast<ShearcellSphereHistory *>(&h), advance,
                                           &out), "sphere_wall");
        double tau[3];
        torque_about_atom(out.torque_a, arm, out.force, tau);
        for (int c = 0; c < 3; c++) {
          force[3 * i + c] += out.force[c];
          torque[3 * i + c] += tau[c];
        }
      }
    double scale[2] = {0.0, 0.0};
    for (size_t i = 0; i < n; i++) {
      scale[0] = std::max(scale[0], norm(now[i].f));
      scale[1] = std::max(scale[1], norm(now[i].t));
    }
    for (size_t i = 0; i < n; i++) {
      const double *mine[2] = {&force[3 * i], &torque[3 * i]};
      const double *theirs[2] = {now[i].f, now[i].t};
      for (int g = 0; g < 2; g++) {
        double diff[3];
        for (int c = 0; c < 3; c++) diff[c] = mine[g][c] - theirs[g][c];
        const double r = norm(diff) / (scale[g] > 0.0 ? scale[g] : 1.0);
        if (r > worst[g]) {
          worst[g] = r;
          worst_step[g] = frames[k].step;
          worst_atom[g] = i + 1;
        }
      }
    }
    prev = now;
  }
  shearcell_pair_params_destroy(params);
  for (auto &kv : cache)
    if (kv.second.shape) shearcell_pair_shape_destroy(kv.second.shape);
  printf("polycheck: %zu frames x %zu atoms, %zu pair evaluations, %zu shapes (largest centre "
         "offset %.1e m): largest difference force %.3e (step %ld, atom %zu), torque %.3e (step "
         "%ld, atom %zu) of the frame's largest magnitude; tolerance %g\n",
         frames.size(), n, evaluations, cache.size(), offset, worst[0], worst_step[0],
         worst_atom[0], worst[1], worst_step[1], worst_atom[1], tolerance);
  return worst[0] <= tolerance && worst[1] <= tolerance ? 0 : 1;
}
