#include "slung/control/reference.hpp"

#include <algorithm>
#include <cmath>

namespace slung::control {

void Reference::sample(double t, model::State& xs, model::Input& us) const {
  const double s = (t - t0) / dt;
  const int n = static_cast<int>(x.size());
  if (s <= 0.0) {
    xs = x.front();
    us = u.front();
    return;
  }
  const int i = static_cast<int>(std::floor(s));
  if (i >= n - 1) {
    xs = x.back();
    us = u.back();
    return;
  }
  const double a = s - i;
  xs = (1.0 - a) * x[i] + a * x[i + 1];
  us = (1.0 - a) * u[i] + a * u[i + 1];
}

}  // namespace slung::control

namespace slung::control {

template <class M>
void make_reference(const M& m, const plan::Plan& plan, double dt, Reference& out) {
  const int sub = std::max(1, static_cast<int>(std::lround(plan.dt / dt)));
  const double h = plan.dt / sub;
  const int N = static_cast<int>(plan.u.size());
  out.t0 = plan.t0;
  out.dt = h;
  out.x.resize(static_cast<std::size_t>(N * sub + 1));
  out.u.resize(out.x.size());
  model::State x = plan.x.front(), nx;
  std::size_t i = 0;
  for (int k = 0; k < N; ++k) {
    for (int s = 0; s < sub; ++s, ++i) {
      out.x[i] = x;
      out.u[i] = plan.u[k];
      m.step(x, plan.u[k], h, nx);
      x = nx;
    }
  }
  out.x[i] = x;
  out.u[i] = plan.u.empty() ? m.hover_input() : plan.u.back();
}

template <class M>
Reference make_reference(const M& m, const plan::Plan& plan, double dt) {
  Reference r;
  make_reference(m, plan, dt, r);
  return r;
}

template void make_reference(const model::SlungFirstOrder&, const plan::Plan&, double, Reference&);
template void make_reference(const model::SlungTimeDelay&, const plan::Plan&, double, Reference&);
template Reference make_reference(const model::SlungFirstOrder&, const plan::Plan&, double);
template Reference make_reference(const model::SlungTimeDelay&, const plan::Plan&, double);

}  // namespace slung::control
