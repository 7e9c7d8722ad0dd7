// calibrate/fit.cpp -- see fit.hpp.
#include "fit.hpp"

#include <nlopt.hpp>

#include <algorithm>
#include <cmath>
#include <exception>
#include <limits>
#include <stdexcept>

namespace granlab {

FitResult fit_parameters(const std::vector<FitParameter>& params, const std::function<double(const std::vector<double>&)>& error,
                         const FitOptions& opt) {
  const size_t n = params.size();
  if (n == 0) throw std::invalid_argument("nothing to fit");
  for (const FitParameter& p : params)
    if (p.log && !(p.lo > 0)) throw std::invalid_argument(p.name + ": a logarithmic scale needs a positive lower bound");
  auto to_model = [&](const std::vector<double>& u) {
    std::vector<double> x(n);
    for (size_t k = 0; k < n; ++k) {
      const FitParameter& p = params[k];
      const double t = std::clamp(u[k], 0.0, 1.0);
      x[k] = p.log ? p.lo * std::pow(p.hi / p.lo, t) : p.lo + t * (p.hi - p.lo);
    }
    return x;
  };
  auto to_unit = [&](const FitParameter& p, double x) {
    if (!(p.hi > p.lo)) return 0.0;
    const double t = p.log ? std::log(x / p.lo) / std::log(p.hi / p.lo) : (x - p.lo) / (p.hi - p.lo);
    return std::clamp(t, 0.0, 1.0);
  };
  FitResult best;
  best.error = std::numeric_limits<double>::infinity();
  // what the error function threw: NLopt would turn it into its own failure, so it is
  // kept, the optimiser stopped, and it is thrown again as it was
  std::exception_ptr thrown;
  auto objective = [&](const std::vector<double>& u) {
    const std::vector<double> x = to_model(u);
    double e = 0;
    try {
      e = error(x);
    } catch (...) {
      thrown = std::current_exception();
      throw nlopt::forced_stop();
    }
    ++best.evaluations;
    if (!std::isfinite(e)) e = 1e6;  // a failed point: far worse than any curve
    if (e < best.error) best.error = e, best.x = x;
    return e;
  };
  nlopt::opt o(opt.algorithm == "sbplx" ? nlopt::LN_SBPLX : nlopt::LN_BOBYQA, static_cast<unsigned>(n));
  o.set_lower_bounds(std::vector<double>(n, 0.0));
  o.set_upper_bounds(std::vector<double>(n, 1.0));
  std::vector<double> u(n), step(n);
  for (size_t k = 0; k < n; ++k) {
    u[k] = to_unit(params[k], params[k].start);
    // a step that stays inside the bounds
    step[k] = std::max(1e-3, std::min(opt.initial_step, std::max(u[k], 1 - u[k]) * 0.999));
  }
  o.set_initial_step(step);
  o.set_xtol_abs(opt.tolerance);
  o.set_maxeval(opt.max_evaluations);
  using Fn = decltype(objective);
  o.set_min_objective(
      [](const std::vector<double>& x, std::vector<double>&, void* data) { return (*static_cast<Fn*>(data))(x); },
      &objective);
  double f = 0;
  try {
    const nlopt::result r = o.optimize(u, f);
    best.stop = r == nlopt::MAXEVAL_REACHED ? "the evaluation budget" : r == nlopt::XTOL_REACHED ? "the parameter tolerance" : "converged";
  } catch (const nlopt::roundoff_limited&) {
    best.stop = "round-off (the objective's noise)";
  } catch (const nlopt::forced_stop&) {
    if (thrown) std::rethrow_exception(thrown);
    throw;
  } catch (const std::runtime_error&) {
    if (thrown) std::rethrow_exception(thrown);
    if (best.x.empty()) throw;
    best.stop = "NLopt failure after the best point";
  }
  return best;
}

}  // namespace granlab
