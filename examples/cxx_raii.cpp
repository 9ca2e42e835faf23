// C++ RAII ownership over granula's C handles.
//
// Every handle lives in a std::unique_ptr whose deleter calls the matching
// granula_*_destroy, so nothing leaks on an early return or an exception,
// and members are destroyed in reverse order of declaration: the context is
// declared first, so it outlives the particle system, the VTK writer and
// the collection made from it (granula_ctx_destroy refuses to run while
// handles live).  A failing status becomes a granula_error exception that
// carries the status and the context's message.
//
// Built by `make check` through pkg-config against the staged install:
//   c++ -std=c++17 cxx_raii.cpp $(pkg-config --cflags --libs granula)
// Run: cxx_raii [output directory]   (writes collision_*.vtp, collision.pvd)
#include <granula.h>

#include <cmath>
#include <cstdio>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace gr {

class error : public std::runtime_error {
 public:
  error(int status, const std::string &what) : std::runtime_error(what), status_(status) {}
  int status() const { return status_; }

 private:
  int status_;
};

template <class T, int (*Destroy)(T *)>
struct deleter {
  void operator()(T *p) const { Destroy(p); }
};

using context_ptr = std::unique_ptr<granula_ctx, deleter<granula_ctx, granula_ctx_destroy>>;
using particles_ptr = std::unique_ptr<granula_particles, deleter<granula_particles, granula_particles_destroy>>;
using vtk_ptr = std::unique_ptr<granula_vtk, deleter<granula_vtk, granula_vtk_destroy>>;
using pvd_ptr = std::unique_ptr<granula_pvd, deleter<granula_pvd, granula_pvd_destroy>>;

// Owns a context; check() turns a status into an exception with its message.
class context {
 public:
  context() {
    granula_ctx *c = nullptr;
    int st = granula_ctx_create(nullptr, nullptr, &c);
    if (st != GRANULA_OK) throw error(st, std::string("granula_ctx_create: ") + granula_strerror(st));
    ctx_.reset(c);
  }
  granula_ctx *get() const { return ctx_.get(); }
  void check(int st) const {
    if (st == GRANULA_OK) return;
    char msg[1024];
    granula_ctx_last_error(ctx_.get(), msg, sizeof msg);
    throw error(st, std::string(granula_status_name(st)) + ": " + msg);
  }
  // Create a handle with create(ctx, &h) and wrap it in its unique_ptr.
  template <class Ptr, class T>
  Ptr make(int (*create)(granula_ctx *, T **)) const {
    T *h = nullptr;
    check(create(ctx_.get(), &h));
    return Ptr(h);
  }

 private:
  context_ptr ctx_;
};

}  // namespace gr

int main(int argc, char **argv) {
  std::string dir = argc > 1 ? argv[1] : ".";
  try {
    gr::context ctx;  // declared first: destroyed last
    auto ps = ctx.make<gr::particles_ptr>(granula_particles_create);
    auto vtk = ctx.make<gr::vtk_ptr>(granula_vtk_create);
    auto pvd = ctx.make<gr::pvd_ptr>(granula_pvd_create);

    // two glass beads (R = 1 mm) meeting head-on at 0.1 m/s each
    const double kn = 1.0e4, density = 2500.0, r = 1.0e-3;
    int mat = 0;
    ctx.check(granula_particles_add_material(ps.get(), &mat));
    ctx.check(granula_particles_set_material(ps.get(), mat, GRANULA_MAT_DENSITY, density));
    ctx.check(granula_particles_set_material(ps.get(), mat, GRANULA_MAT_KN, kn));
    ctx.check(granula_particles_set_material(ps.get(), mat, GRANULA_MAT_KS, 0.5 * kn));
    std::vector<double> pos = {-1.005e-3, 0, 0, 1.005e-3, 0, 0}, vel = {0.1, 0, 0, -0.1, 0, 0};
    std::vector<double> rad = {r, r};
    std::vector<int> mats = {mat, mat};
    ctx.check(granula_particles_add(ps.get(), 2, pos.data(), vel.data(), rad.data(), mats.data(), nullptr));
    double dtc = 0.0;
    ctx.check(granula_particles_critical_timestep(ps.get(), &dtc));
    ctx.check(granula_particles_set_timestep(ps.get(), dtc / 50.0));

    for (int frame = 0; frame <= 4; frame++) {
      char name[64];
      std::snprintf(name, sizeof name, "collision_%04d.vtp", frame);
      ctx.check(granula_vtk_save_particles(vtk.get(), ps.get(), (dir + "/" + name).c_str()));
      double t = 0.0;
      ctx.check(granula_particles_measure(ps.get(), GRANULA_M_TIME, &t));
      ctx.check(granula_pvd_add(pvd.get(), t, name));
      ctx.check(granula_particles_step(ps.get(), 100));
    }
    ctx.check(granula_pvd_save(pvd.get(), (dir + "/collision.pvd").c_str()));

    double v[6];
    ctx.check(granula_particles_get(ps.get(), GRANULA_P_VELOCITY, 0, 2, v));
    std::printf("cxx_raii: after the collision v = %+.6f, %+.6f m/s (undamped: -/+0.1)\n", v[0], v[3]);

    // an error surfaces as an exception; the handles are still released
    try {
      ctx.check(granula_particles_set_timestep(ps.get(), -1.0));
    } catch (const gr::error &e) {
      std::printf("cxx_raii: caught %s\n", e.what());
    }
    if (std::fabs(v[0] + 0.1) > 1e-3 || std::fabs(v[3] - 0.1) > 1e-3) return 1;
  } catch (const gr::error &e) {
    std::fprintf(stderr, "cxx_raii: %s\n", e.what());
    return 1;
  }
  return 0;
}
