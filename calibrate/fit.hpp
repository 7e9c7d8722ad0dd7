// calibrate/fit.hpp -- bounded fitting of a few model parameters with NLopt.
//
// The parameters are scaled to [0, 1] inside their bounds so that one initial step and
// one tolerance serve them all: linearly, or logarithmically for a parameter whose bounds
// span decades (a stiffness, a Young's modulus), so that a step is a factor, not a sum. BOBYQA (Powell 2009; derivative-free, a quadratic model
// in a trust region, the right tool for a few parameters of an expensive objective) by
// default; Sbplx (Rowan's subplex) on request. An evaluation is a set of DEM runs, so
// the budget is counted in evaluations, and the tolerance is coarse: the seed-to-seed
// noise of the objective makes finer steps meaningless.
#pragma once

#include <functional>
#include <string>
#include <vector>

namespace granlab {

struct FitParameter {
  std::string name;  // what it is (a JSON pointer, for the caller)
  double lo = 0, hi = 1;
  double start = 0.5;
  bool log = false;  // scaled by log(x / lo) / log(hi / lo); needs lo > 0
};

struct FitOptions {
  std::string algorithm = "bobyqa";  // "bobyqa" | "sbplx"
  int max_evaluations = 20;
  double initial_step = 0.25;        // of each parameter's range
  double tolerance = 0.01;           // of each parameter's range
};

struct FitResult {
  std::vector<double> x;   // the best parameters found
  double error = 0;        // the objective there
  int evaluations = 0;
  std::string stop;        // why NLopt stopped
};

// Minimises `error(x)` over the bounds. The objective may return +inf for a point
// whose runs failed; the fit then steps away from it.
FitResult fit_parameters(const std::vector<FitParameter>& params, const std::function<double(const std::vector<double>&)>& error,
                         const FitOptions& opt);

}  // namespace granlab
