// nanobind definitions of slung._core, the compiled half of the Python package `slung`
// (docs/python.md). Binding definitions only: every computation is the C++ library's, through its
// public headers (the jobs behind the CLI, the io readers and writers, the planners, the MPC and the
// models). The Python layer (python/slung/*.py) adds the documented API on top.
//
// Arrays: inputs are float64 C-contiguous NumPy arrays (the Python layer converts and checks the
// shapes first); outputs are new float64 arrays that own a copy. The GIL is released during solves
// and flights (the inputs are converted before, the outputs after).
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>
#include <nanobind/stl/optional.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/tuple.h>
#include <nanobind/stl/unique_ptr.h>
#include <nanobind/stl/vector.h>

#include <chrono>
#include <cstdint>
#include <memory>
#include <string>
#include <variant>
#include <vector>

#include <fmt/format.h>

#include "slung/control/mpc.hpp"
#include "slung/control/reference.hpp"
#include "slung/core/deadline.hpp"
#include "slung/core/error.hpp"
#include "slung/core/result.hpp"
#include "slung/core/scenario.hpp"
#include "slung/io/result_io.hpp"
#include "slung/io/scenario_io.hpp"
#include "slung/jobs/run.hpp"
#include "slung/model/first_order.hpp"
#include "slung/model/time_delay.hpp"
#include "slung/plan/planner.hpp"
#include "slung/sim/attitude_log.hpp"
#include "slung/view/view.hpp"

namespace nb = nanobind;
using namespace nb::literals;

namespace {

using slung::Quat;
using slung::Vec3;
using slung::model::Input;
using slung::model::State;
using InArray = nb::ndarray<const double, nb::c_contig, nb::device::cpu>;
using OutArray = nb::ndarray<nb::numpy, double>;
constexpr int kNx = State::RowsAtCompileTime, kNu = Input::RowsAtCompileTime;

// ---------------------------------------------------------------------------------------------
// arrays

/// A new (rows, cols) float64 array (cols 0: shape (rows,)) filled by fill(double* data).
template <class F>
OutArray new_array(std::size_t rows, std::size_t cols, F&& fill) {
  const std::size_t n = rows * (cols == 0 ? 1 : cols);
  double* data = new double[n == 0 ? 1 : n];
  fill(data);
  nb::capsule owner(data, [](void* p) noexcept { delete[] static_cast<double*>(p); });
  if (cols == 0) return OutArray(data, {rows}, owner);
  return OutArray(data, {rows, cols}, owner);
}

OutArray rows_of(const std::vector<Vec3>& v) {
  return new_array(v.size(), 3, [&](double* d) {
    for (std::size_t i = 0; i < v.size(); ++i)
      for (int j = 0; j < 3; ++j) d[3 * i + j] = v[i](j);
  });
}

OutArray rows_of(const std::vector<Quat>& v) {  // [w, x, y, z]
  return new_array(v.size(), 4, [&](double* d) {
    for (std::size_t i = 0; i < v.size(); ++i) {
      d[4 * i] = v[i].w();
      d[4 * i + 1] = v[i].x();
      d[4 * i + 2] = v[i].y();
      d[4 * i + 3] = v[i].z();
    }
  });
}

OutArray values_of(const std::vector<double>& v) {
  return new_array(v.size(), 0, [&](double* d) { std::copy(v.begin(), v.end(), d); });
}

template <class Vec>
OutArray matrix_rows(const std::vector<Vec>& v, int width) {
  return new_array(v.size(), static_cast<std::size_t>(width), [&](double* d) {
    for (std::size_t i = 0; i < v.size(); ++i)
      for (int j = 0; j < width; ++j) d[static_cast<std::size_t>(width) * i + j] = v[i](j);
  });
}

template <class Mat>
OutArray matrix(const Mat& m) {
  return new_array(static_cast<std::size_t>(m.rows()), static_cast<std::size_t>(m.cols()), [&](double* d) {
    for (int i = 0; i < m.rows(); ++i)
      for (int j = 0; j < m.cols(); ++j) d[static_cast<std::size_t>(i * m.cols() + j)] = m(i, j);
  });
}

template <int N>
OutArray vector_out(const Eigen::Matrix<double, N, 1>& v) {
  return new_array(N, 0, [&](double* d) {
    for (int i = 0; i < N; ++i) d[i] = v(i);
  });
}

template <int N>
Eigen::Matrix<double, N, 1> vector_arg(const InArray& a, const char* name) {
  if (a.ndim() != 1 || a.shape(0) != static_cast<std::size_t>(N))
    throw slung::InvalidInput(name, fmt::format("must be an array of shape ({},)", N));
  Eigen::Matrix<double, N, 1> v;
  for (int i = 0; i < N; ++i) v(i) = a.data()[i];
  return v;
}

std::vector<double> list_arg(const InArray& a, const char* name) {
  if (a.ndim() != 1) throw slung::InvalidInput(name, "must be a 1-D array");
  return std::vector<double>(a.data(), a.data() + a.shape(0));
}

nb::dict trajectory_dict(const slung::Trajectory& tr) {
  nb::dict d;
  d["t"] = values_of(tr.t);
  d["load_position"] = rows_of(tr.load_position);
  d["load_velocity"] = rows_of(tr.load_velocity);
  nb::list vehicles, cables;
  for (const slung::VehicleTrack& v : tr.vehicles) {
    nb::dict vd;
    vd["position"] = rows_of(v.position);
    vd["velocity"] = rows_of(v.velocity);
    vd["attitude_wxyz"] = rows_of(v.attitude);
    vd["thrust"] = values_of(v.thrust);
    vehicles.append(vd);
  }
  for (const slung::CableTrack& c : tr.cables) {
    nb::dict cd;
    cd["tension"] = rows_of(c.tension);
    cables.append(cd);
  }
  d["vehicles"] = vehicles;
  d["cables"] = cables;
  return d;
}

// ---------------------------------------------------------------------------------------------
// models, planners, MPC: one wrapper over both planning models (vehicle.attitude_model)

using AnyModel = std::variant<slung::model::SlungFirstOrder, slung::model::SlungTimeDelay>;

AnyModel model_of(const slung::Scenario& sc) {
  if (sc.vehicle.attitude_model == slung::AttitudeModel::TimeDelay) return slung::model::SlungTimeDelay::from(sc);
  return slung::model::SlungFirstOrder::from(sc);
}

const char* model_name(const slung::Scenario& sc) {
  return sc.vehicle.attitude_model == slung::AttitudeModel::TimeDelay ? "time_delay" : "first_order";
}

struct Model {
  AnyModel m;
  std::string kind;
  explicit Model(const slung::Scenario& sc) : m(model_of(sc)), kind(model_name(sc)) {}
};

struct Planner {
  std::variant<std::unique_ptr<slung::plan::Planner>, std::unique_ptr<slung::plan::TimeDelayPlanner>> p;
  std::string kind;
  Planner(const slung::Scenario& sc, int horizon) : kind(model_name(sc)) {
    if (sc.system != slung::SystemKind::Single)
      throw slung::InvalidInput("system", "the planner, the MPC and the model are for system: single");
    if (sc.vehicle.attitude_model == slung::AttitudeModel::TimeDelay)
      p = std::make_unique<slung::plan::TimeDelayPlanner>(sc, horizon);
    else
      p = std::make_unique<slung::plan::Planner>(sc, horizon);
  }
};

struct Mpc {
  std::variant<std::unique_ptr<slung::control::Mpc>, std::unique_ptr<slung::control::TimeDelayMpc>> c;
  slung::control::Reference ref;
  explicit Mpc(const slung::Scenario& sc) {
    if (sc.system != slung::SystemKind::Single)
      throw slung::InvalidInput("system", "the planner, the MPC and the model are for system: single");
    if (sc.vehicle.attitude_model == slung::AttitudeModel::TimeDelay)
      c = std::make_unique<slung::control::TimeDelayMpc>(sc);
    else
      c = std::make_unique<slung::control::Mpc>(sc);
    std::visit([&](auto& mpc) { mpc->set_goal(sc.goal_load); }, c);
  }
};

/// The command deadline of one call (the CLI's --time-limit), cleared however the call ends.
struct CommandDeadline {
  explicit CommandDeadline(double seconds) { slung::set_command_time_limit(seconds); }
  ~CommandDeadline() { slung::clear_command_deadline(); }
  CommandDeadline(const CommandDeadline&) = delete;
  CommandDeadline& operator=(const CommandDeadline&) = delete;
};

nb::dict step_info_dict(const slung::control::MpcStepInfo& i) {
  nb::dict d;
  d["horizon"] = i.horizon;
  d["iterations"] = i.iterations;
  d["cost"] = i.cost;
  d["warm"] = i.warm;
  d["fallback"] = i.fallback;
  d["status"] = slung::control::to_string(i.status);
  d["tension_floor"] = i.tension_floor;
  return d;
}

// ---------------------------------------------------------------------------------------------
// errors: InvalidInput -> slung.InvalidInput (a ValueError) with the CLI's message and .field

nb::handle g_invalid_input;

void translate(const std::exception_ptr& p, void*) {
  try {
    std::rethrow_exception(p);
  } catch (const slung::InvalidInput& e) {
    nb::object exc = nb::borrow(g_invalid_input)(e.what());
    exc.attr("field") = e.field();
    exc.attr("reason") = e.reason();
    PyErr_SetObject(g_invalid_input.ptr(), exc.ptr());
  }
}

}  // namespace

NB_MODULE(_core, m) {
  m.doc() = "slung's C++ library (binding definitions; the documented API is the package `slung`)";

  // InvalidInput: the CLI's message (what()), and .field / .reason set by translate().
  static nb::exception<slung::InvalidInput> invalid(m, "InvalidInput", PyExc_ValueError);
  g_invalid_input = invalid;
  nb::register_exception_translator(translate);

  // --- scenario -------------------------------------------------------------------------------
  nb::class_<slung::Scenario>(m, "Scenario")
      .def_ro("source", &slung::Scenario::source)
      .def_ro("name", &slung::Scenario::name)
      .def_prop_ro("system", [](const slung::Scenario& s) { return s.system == slung::SystemKind::Team ? "team" : "single"; })
      .def_prop_ro("attitude_model", [](const slung::Scenario& s) { return std::string(model_name(s)); })
      .def_prop_ro("start_load", [](const slung::Scenario& s) { return vector_out<3>(s.start_load); }, nb::rv_policy::automatic)
      .def_prop_ro("goal_load", [](const slung::Scenario& s) { return vector_out<3>(s.goal_load); }, nb::rv_policy::automatic)
      .def("to_json", [](const slung::Scenario& s) { return slung::io::scenario_to_json(s).dump(); });
  m.def("load_scenario", &slung::io::load_scenario, "path"_a);
  m.def("parse_scenario", &slung::io::parse_scenario, "text"_a, "source"_a);

  // --- results --------------------------------------------------------------------------------
  nb::class_<slung::Result>(m, "Result")
      .def_ro("system", &slung::Result::system)
      .def_ro("command", &slung::Result::command)
      .def_prop_ro("status", [](const slung::Result& r) { return std::string(slung::to_string(r.status)); })
      .def_ro("message", &slung::Result::message)
      .def("trajectory", [](const slung::Result& r) { return trajectory_dict(r.trajectory); })
      .def("reference", [](const slung::Result& r) -> nb::object {
        if (!r.reference) return nb::none();
        return trajectory_dict(*r.reference);
      })
      .def("to_json", [](const slung::Result& r) { return slung::io::result_to_json(r).dump(); });

  m.def("plan", [](const slung::Scenario& sc, double time_limit) {
    nb::gil_scoped_release release;
    const CommandDeadline deadline(time_limit);
    return slung::jobs::run_plan(sc, sc.source);
  }, "scenario"_a, "time_limit"_a);
  m.def("simulate", [](const slung::Scenario& sc, std::uint64_t seed, const std::string& baseline, double time_limit) {
    nb::gil_scoped_release release;
    const CommandDeadline deadline(time_limit);
    return slung::jobs::run_simulate(sc, seed, baseline, sc.source);
  }, "scenario"_a, "seed"_a, "baseline"_a, "time_limit"_a);

  // `slung bench` (JSON text), and the wall time of the C++ plan call alone (what a Python plan
  // call's overhead is measured against: examples/python_gap.py, docs/python.md).
  m.def("bench", [](const slung::Scenario& sc, int repeats, double time_limit) {
    if (repeats < 1) throw slung::InvalidInput("repeats", fmt::format("must be >= 1, got {}", repeats));
    nb::gil_scoped_release release;
    const CommandDeadline deadline(time_limit);
    return slung::jobs::run_bench(sc, repeats, sc.source).dump();
  }, "scenario"_a, "repeats"_a, "time_limit"_a);
  m.def("time_plan_ms", [](const slung::Scenario& sc, int repeats) {
    std::vector<double> ms;
    nb::gil_scoped_release release;
    for (int i = 0; i < repeats; ++i) {
      const auto t0 = std::chrono::steady_clock::now();
      const slung::Result r = slung::jobs::run_plan(sc, sc.source);
      ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
    }
    return ms;
  }, "scenario"_a, "repeats"_a);

  // Result files: parsed and checked as `slung view` does; the JSON travels as text.
  m.def("load_result_text", [](const std::string& path) { return slung::io::load_result(path).dump(); }, "path"_a);
  m.def("check_result_text", [](const std::string& text, const std::string& source) {
    return slung::io::parse_result(text, source).dump();
  }, "text"_a, "source"_a);
  m.def("write_text_atomic", &slung::io::write_file_atomic, "path"_a, "contents"_a);
  m.def("render_view_html", [](const std::string& result_json) {
    const nlohmann::json j = slung::io::parse_result(result_json, "result");
    return slung::view::render_view_html(j);
  }, "result_json"_a);
  m.def("viewer_available", &slung::view::viewer_available);

  // --- plans, planner, MPC, models ------------------------------------------------------------
  nb::class_<slung::plan::Plan>(m, "Plan")
      .def_ro("dt", &slung::plan::Plan::dt)
      .def_ro("t0", &slung::plan::Plan::t0)
      .def_prop_ro("x", [](const slung::plan::Plan& p) { return matrix_rows(p.x, kNx); }, nb::rv_policy::automatic)
      .def_prop_ro("u", [](const slung::plan::Plan& p) { return matrix_rows(p.u, kNu); }, nb::rv_policy::automatic)
      .def_prop_ro("status", [](const slung::plan::Plan& p) { return std::string(slung::to_string(p.info.status)); })
      .def_prop_ro("message", [](const slung::plan::Plan& p) { return p.info.message; })
      .def_prop_ro("info", [](const slung::plan::Plan& p) {
        const slung::plan::PlanInfo& i = p.info;
        nb::dict d;
        d["outer_iterations"] = i.outer_iterations;
        d["iterations"] = i.iterations;
        d["cost"] = i.cost;
        d["max_violation"] = i.max_violation;
        d["solve_ms"] = i.solve_ms;
        d["attempts"] = i.attempts;
        d["final_distance"] = i.final_distance;
        d["final_speed"] = i.final_speed;
        return d;
      });

  nb::class_<Planner>(m, "Planner")
      .def(nb::init<const slung::Scenario&, int>(), "scenario"_a, "horizon"_a)
      .def_ro("kind", &Planner::kind)
      .def("set_time_budget", [](Planner& self, double seconds) {
        if (!(seconds > 0.0)) throw slung::InvalidInput("time_budget", fmt::format("must be > 0, got {} s", seconds));
        std::visit([&](auto& p) { p->set_time_budget(seconds); }, self.p);
      }, "seconds"_a)
      .def("plan", [](Planner& self, const InArray& x0, const InArray& goal, double t0, const slung::plan::Plan* warm) {
        const State x = vector_arg<kNx>(x0, "x0");
        const Vec3 g = vector_arg<3>(goal, "goal");
        if (warm && !warm->valid()) throw slung::InvalidInput("warm", "is an empty plan");
        nb::gil_scoped_release release;
        return std::visit([&](auto& p) { return p->plan(x, g, t0, warm); }, self.p);
      }, "x0"_a, "goal"_a, "t0"_a, "warm"_a.none());

  m.def("plan_to_goal", [](const slung::Scenario& sc, const InArray& x0, const InArray& goal) {
    const State x = vector_arg<kNx>(x0, "x0");
    const Vec3 g = vector_arg<3>(goal, "goal");
    nb::gil_scoped_release release;
    if (sc.vehicle.attitude_model == slung::AttitudeModel::TimeDelay)
      return slung::plan::plan_to_goal<slung::model::SlungTimeDelay>(sc, x, g);
    return slung::plan::plan_to_goal<slung::model::SlungFirstOrder>(sc, x, g);
  }, "scenario"_a, "x0"_a, "goal"_a);

  nb::class_<Mpc>(m, "Mpc")
      .def(nb::init<const slung::Scenario&>(), "scenario"_a)
      .def("set_reference", [](Mpc& self, const slung::plan::Plan& p, double dt) {
        if (!p.valid()) throw slung::InvalidInput("plan", "is an empty plan");
        if (!(dt > 0.0)) throw slung::InvalidInput("dt", fmt::format("must be > 0, got {}", dt));
        std::visit([&](auto& c) {
          slung::control::make_reference(c->model(), p, dt, self.ref);
          c->set_reference(&self.ref);
          c->reset();
        }, self.c);
      }, "plan"_a, "dt"_a)
      .def("set_goal", [](Mpc& self, const InArray& goal) {
        const Vec3 g = vector_arg<3>(goal, "goal");
        std::visit([&](auto& c) { c->set_goal(g); }, self.c);
      }, "goal"_a)
      .def("reset", [](Mpc& self) { std::visit([](auto& c) { c->reset(); }, self.c); })
      .def("step", [](Mpc& self, double t, const InArray& x0) {
        if (self.ref.empty()) throw slung::InvalidInput("reference", "set_reference() first");
        const State x = vector_arg<kNx>(x0, "x");
        slung::control::MpcStepInfo info;
        Input u;
        {
          nb::gil_scoped_release release;
          u = std::visit([&](auto& c) { return Input(c->step(t, x, &info)); }, self.c);
        }
        return nb::make_tuple(vector_out<kNu>(u), step_info_dict(info));
      }, "t"_a, "x"_a);

  nb::class_<Model>(m, "Model")
      .def(nb::init<const slung::Scenario&>(), "scenario"_a)
      .def_ro("kind", &Model::kind)
      .def("step", [](const Model& self, const InArray& x0, const InArray& u0, double h) {
        const State x = vector_arg<kNx>(x0, "x");
        const Input u = vector_arg<kNu>(u0, "u");
        State next;
        std::visit([&](const auto& mdl) { mdl.step(x, u, h, next); }, self.m);
        return vector_out<kNx>(next);
      }, "x"_a, "u"_a, "h"_a)
      .def("step_jacobians", [](const Model& self, const InArray& x0, const InArray& u0, double h) {
        const State x = vector_arg<kNx>(x0, "x");
        const Input u = vector_arg<kNu>(u0, "u");
        State next;
        Eigen::Matrix<double, kNx, kNx> A;
        Eigen::Matrix<double, kNx, kNu> B;
        std::visit([&](const auto& mdl) { mdl.step_jacobians(x, u, h, next, A, B); }, self.m);
        return nb::make_tuple(vector_out<kNx>(next), matrix(A), matrix(B));
      }, "x"_a, "u"_a, "h"_a)
      .def("dynamics", [](const Model& self, const InArray& x0, const InArray& u0) {
        const State x = vector_arg<kNx>(x0, "x");
        const Input u = vector_arg<kNu>(u0, "u");
        State xdot;
        Eigen::Matrix<double, kNx, kNx> A;
        Eigen::Matrix<double, kNx, kNu> B;
        std::visit([&](const auto& mdl) { mdl.dynamics_jacobians(x, u, xdot, A, B); }, self.m);
        return nb::make_tuple(vector_out<kNx>(xdot), matrix(A), matrix(B));
      }, "x"_a, "u"_a)
      .def("rest_state", [](const Model& self, const InArray& p) {
        const Vec3 pl = vector_arg<3>(p, "load_position");
        return vector_out<kNx>(std::visit([&](const auto& mdl) { return State(mdl.rest_state(pl)); }, self.m));
      }, "load_position"_a)
      .def("hover_input", [](const Model& self) {
        return vector_out<kNu>(std::visit([](const auto& mdl) { return Input(mdl.hover_input()); }, self.m));
      })
      .def("tension", [](const Model& self, const InArray& x0, const InArray& u0) {
        const State x = vector_arg<kNx>(x0, "x");
        const Input u = vector_arg<kNu>(u0, "u");
        return std::visit([&](const auto& mdl) { return mdl.tension(x, u); }, self.m);
      }, "x"_a, "u"_a);

  // --- truth-model attitude logs (identification fixtures) -----------------------------------
  m.def("fly_attitude_commands", [](const slung::Scenario& sc, double dt, const InArray& roll, const InArray& pitch,
                                    const InArray& yaw) {
    slung::sim::AttitudeCommands cmd;
    cmd.dt = dt;
    cmd.roll = list_arg(roll, "roll");
    cmd.pitch = list_arg(pitch, "pitch");
    cmd.yaw = list_arg(yaw, "yaw");
    slung::sim::AttitudeLog log;
    {
      nb::gil_scoped_release release;
      log = slung::sim::fly_attitude_commands(sc, cmd);
    }
    nb::dict d;
    d["t"] = values_of(log.t);
    d["attitude_wxyz"] = rows_of(log.attitude);
    d["roll_t"] = values_of(log.roll_t);
    d["pitch_t"] = values_of(log.pitch_t);
    return d;
  }, "scenario"_a, "dt"_a, "roll"_a, "pitch"_a, "yaw"_a);
}
