#include "verify/ipopt_problems.hpp"

#include <IpIpoptApplication.hpp>
#include <IpSolveStatistics.hpp>
#include <IpTNLP.hpp>
#include <algorithm>
#include <cmath>
#include <sstream>

#include "quadtrack/verify/leg_derivatives.hpp"

namespace quadtrack::verify {

namespace {

using Ipopt::Index;
using Ipopt::Number;

// Ipopt's "no bound" (nlp_upper_bound_inf defaults to 1e19).
constexpr Number kInfinity = 2e19;
// The post-solve check: constraints hold to this [m, rad, and the sigma
// constraints' units m^2, m^4].
constexpr double kCheckTolerance = 1e-7;

const char* statusName(Ipopt::ApplicationReturnStatus status) {
  switch (status) {
    case Ipopt::Solve_Succeeded: return "Solve_Succeeded";
    case Ipopt::Solved_To_Acceptable_Level: return "Solved_To_Acceptable_Level";
    case Ipopt::Infeasible_Problem_Detected: return "Infeasible_Problem_Detected";
    case Ipopt::Search_Direction_Becomes_Too_Small: return "Search_Direction_Becomes_Too_Small";
    case Ipopt::Diverging_Iterates: return "Diverging_Iterates";
    case Ipopt::User_Requested_Stop: return "User_Requested_Stop";
    case Ipopt::Feasible_Point_Found: return "Feasible_Point_Found";
    case Ipopt::Maximum_Iterations_Exceeded: return "Maximum_Iterations_Exceeded";
    case Ipopt::Restoration_Failed: return "Restoration_Failed";
    case Ipopt::Error_In_Step_Computation: return "Error_In_Step_Computation";
    case Ipopt::Maximum_CpuTime_Exceeded: return "Maximum_CpuTime_Exceeded";
    case Ipopt::Not_Enough_Degrees_Of_Freedom: return "Not_Enough_Degrees_Of_Freedom";
    case Ipopt::Invalid_Problem_Definition: return "Invalid_Problem_Definition";
    case Ipopt::Invalid_Option: return "Invalid_Option";
    case Ipopt::Invalid_Number_Detected: return "Invalid_Number_Detected";
    case Ipopt::Unrecoverable_Exception: return "Unrecoverable_Exception";
    case Ipopt::NonIpopt_Exception_Thrown: return "NonIpopt_Exception_Thrown";
    case Ipopt::Insufficient_Memory: return "Insufficient_Memory";
    case Ipopt::Internal_Error: return "Internal_Error";
  }
  return "Unknown_Status";
}

bool usableStatus(Ipopt::ApplicationReturnStatus status) {
  return status == Ipopt::Solve_Succeeded || status == Ipopt::Solved_To_Acceptable_Level;
}

Eigen::Vector3d jointsAt(const Number* x, int offset) {
  return Eigen::Vector3d(x[offset], x[offset + 1], x[offset + 2]);
}

// Lower triangle of a 3x3 block, row-major: (0,0) (1,0) (1,1) (2,0) (2,1) (2,2).
constexpr int kLowerRow[6] = {0, 1, 1, 2, 2, 2};
constexpr int kLowerCol[6] = {0, 0, 1, 0, 1, 2};

// ---------------------------------------------------------------------------
// The segment problem. x = [r, q_0, ..., q_M]; P = M + 1 samples; constraint
// rows: FK 3j+k (k = x, y, z of sample j), branch 3P + 2j + i, and with
// sigma_min > 0 sigma 5P + 3j + i (leg_derivatives.hpp).
class SegmentTnlp : public Ipopt::TNLP {
 public:
  // The problem data change between solves of one structure (ReOptimizeTNLP).
  void set(const SegmentProblem& problem, const IpoptIterate* start, IpoptIterate* solution) {
    p_ = problem;
    start_ = start;
    solution_ = solution;
  }
  bool sameStructure(const SegmentProblem& problem) const {
    return problem.points() == points() && (problem.sigma_min_m > 0.0) == withSigma();
  }

  int points() const { return p_.points(); }
  bool withSigma() const { return p_.sigma_min_m > 0.0; }
  double sample(int j) const { return p_.fractions[static_cast<std::size_t>(j)]; }
  static int qIndex(int j) { return 1 + 3 * j; }
  int branchRow(int j) const { return 3 * points() + 2 * j; }
  int sigmaRow(int j) const { return 5 * points() + 3 * j; }

  bool get_nlp_info(Index& n, Index& m, Index& nnz_jac_g, Index& nnz_h_lag,
                    IndexStyleEnum& index_style) override {
    n = 1 + 3 * points();
    m = (withSigma() ? 8 : 5) * points();
    nnz_jac_g = (15 + (withSigma() ? 4 : 0)) * points();
    nnz_h_lag = 6 * points();
    index_style = C_STYLE;
    return true;
  }

  bool get_bounds_info(Index, Number* x_l, Number* x_u, Index, Number* g_l, Number* g_u) override {
    x_l[0] = 0.0;
    x_u[0] = p_.r_upper_m;
    const Eigen::Vector3d sigma_lower = sigmaConstraintLower(p_.leg, p_.sigma_min_m);
    for (int j = 0; j < points(); ++j) {
      for (int k = 0; k < 3; ++k) {
        x_l[qIndex(j) + k] = p_.leg.q_min_rad(k);
        x_u[qIndex(j) + k] = p_.leg.q_max_rad(k);
        // FK(q_j) - s_j r d = p_0: the constant goes in the bounds.
        g_l[3 * j + k] = g_u[3 * j + k] = p_.p0_H(k);
        if (withSigma()) {
          g_l[sigmaRow(j) + k] = sigma_lower(k);
          g_u[sigmaRow(j) + k] = kInfinity;
        }
      }
      for (int i = 0; i < 2; ++i) {
        g_l[branchRow(j) + i] = 0.0;
        g_u[branchRow(j) + i] = kInfinity;
      }
    }
    return true;
  }

  bool get_starting_point(Index n, bool init_x, Number* x, bool init_z, Number* z_L, Number* z_U,
                          Index m, bool init_lambda, Number* lambda) override {
    const IpoptIterate& start = *start_;
    if (init_x) std::copy(start.x.begin(), start.x.end(), x);
    if (init_z) {
      if (start.z_L.size() != static_cast<std::size_t>(n)) return false;
      std::copy(start.z_L.begin(), start.z_L.end(), z_L);
      std::copy(start.z_U.begin(), start.z_U.end(), z_U);
    }
    if (init_lambda) {
      if (start.lambda.size() != static_cast<std::size_t>(m)) return false;
      std::copy(start.lambda.begin(), start.lambda.end(), lambda);
    }
    return true;
  }

  bool eval_f(Index, const Number* x, bool, Number& obj_value) override {
    obj_value = -x[0];  // maximise r
    return true;
  }

  bool eval_grad_f(Index n, const Number*, bool, Number* grad_f) override {
    std::fill(grad_f, grad_f + n, 0.0);
    grad_f[0] = -1.0;
    return true;
  }

  bool eval_g(Index, const Number* x, bool, Index, Number* g) override {
    for (int j = 0; j < points(); ++j) {
      const Eigen::Vector3d q = jointsAt(x, qIndex(j));
      const Eigen::Vector3d fk = footPosition(p_.leg, q) - sample(j) * x[0] * p_.direction_H;
      for (int k = 0; k < 3; ++k) g[3 * j + k] = fk(k);
      const Eigen::Vector2d b = branchConstraints(p_.leg, q, p_.branch).value;
      for (int i = 0; i < 2; ++i) g[branchRow(j) + i] = b(i);
      if (withSigma()) {
        const Eigen::Vector3d c = sigmaConstraints(p_.leg, q, p_.sigma_min_m).value;
        for (int i = 0; i < 3; ++i) g[sigmaRow(j) + i] = c(i);
      }
    }
    return true;
  }

  bool eval_jac_g(Index, const Number* x, bool, Index, Index, Index* iRow, Index* jCol,
                  Number* values) override {
    int e = 0;
    for (int j = 0; j < points(); ++j) {
      Eigen::Matrix3d J;
      if (values != nullptr) J = footJacobian(p_.leg, jointsAt(x, qIndex(j)));
      for (int k = 0; k < 3; ++k) {
        const int row = 3 * j + k;
        if (values == nullptr) {
          iRow[e] = row;
          jCol[e++] = 0;
          for (int c = 0; c < 3; ++c) {
            iRow[e] = row;
            jCol[e++] = qIndex(j) + c;
          }
        } else {
          values[e++] = -sample(j) * p_.direction_H(k);
          for (int c = 0; c < 3; ++c) values[e++] = J(k, c);
        }
      }
    }
    // b_0 depends on q2, q3; b_1 on q3 only.
    for (int j = 0; j < points(); ++j) {
      const int row = branchRow(j);
      if (values == nullptr) {
        const int rows[3] = {row, row, row + 1};
        const int cols[3] = {qIndex(j) + 1, qIndex(j) + 2, qIndex(j) + 2};
        for (int i = 0; i < 3; ++i) {
          iRow[e] = rows[i];
          jCol[e++] = cols[i];
        }
      } else {
        const Eigen::Matrix<double, 2, 3> G =
            branchConstraints(p_.leg, jointsAt(x, qIndex(j)), p_.branch).gradient;
        values[e++] = G(0, 1);
        values[e++] = G(0, 2);
        values[e++] = G(1, 2);
      }
    }
    if (!withSigma()) return true;
    // c_0 depends on q2, q3; c_1 and c_2 on q3 only.
    for (int j = 0; j < points(); ++j) {
      const int row = sigmaRow(j);
      if (values == nullptr) {
        const int rows[4] = {row, row, row + 1, row + 2};
        const int cols[4] = {qIndex(j) + 1, qIndex(j) + 2, qIndex(j) + 2, qIndex(j) + 2};
        for (int i = 0; i < 4; ++i) {
          iRow[e] = rows[i];
          jCol[e++] = cols[i];
        }
      } else {
        const Eigen::Matrix3d G =
            sigmaConstraints(p_.leg, jointsAt(x, qIndex(j)), p_.sigma_min_m).gradient;
        values[e++] = G(0, 1);
        values[e++] = G(0, 2);
        values[e++] = G(1, 2);
        values[e++] = G(2, 2);
      }
    }
    return true;
  }

  bool eval_h(Index, const Number* x, bool, Number, Index, const Number* lambda, bool, Index,
              Index* iRow, Index* jCol, Number* values) override {
    // The objective and the r terms are linear: only the q_j blocks.
    for (int j = 0; j < points(); ++j) {
      if (values == nullptr) {
        for (int t = 0; t < 6; ++t) {
          iRow[6 * j + t] = qIndex(j) + kLowerRow[t];
          jCol[6 * j + t] = qIndex(j) + kLowerCol[t];
        }
        continue;
      }
      const Eigen::Vector3d q = jointsAt(x, qIndex(j));
      const std::array<Eigen::Matrix3d, 3> H = footHessians(p_.leg, q);
      Eigen::Matrix3d block =
          lambda[3 * j] * H[0] + lambda[3 * j + 1] * H[1] + lambda[3 * j + 2] * H[2];
      const BranchConstraints b = branchConstraints(p_.leg, q, p_.branch);
      for (int i = 0; i < 2; ++i) block += lambda[branchRow(j) + i] * b.hessian[i];
      if (withSigma()) {
        const SigmaConstraints c = sigmaConstraints(p_.leg, q, p_.sigma_min_m);
        for (int i = 0; i < 3; ++i) block += lambda[sigmaRow(j) + i] * c.hessian[i];
      }
      for (int t = 0; t < 6; ++t) values[6 * j + t] = block(kLowerRow[t], kLowerCol[t]);
    }
    return true;
  }

  void finalize_solution(Ipopt::SolverReturn, Index n, const Number* x, const Number* z_L,
                         const Number* z_U, Index m, const Number*, const Number* lambda, Number,
                         const Ipopt::IpoptData*, Ipopt::IpoptCalculatedQuantities*) override {
    solution_->x.assign(x, x + n);
    solution_->z_L.assign(z_L, z_L + n);
    solution_->z_U.assign(z_U, z_U + n);
    solution_->lambda.assign(lambda, lambda + m);
  }

 private:
  SegmentProblem p_;
  const IpoptIterate* start_ = nullptr;
  IpoptIterate* solution_ = nullptr;
};

// ---------------------------------------------------------------------------
// The nearest-point problem. x = q; with sigma_min > 0, three sigma rows.
class NearestTnlp : public Ipopt::TNLP {
 public:
  NearestTnlp(const NearestProblem& problem, const Eigen::Vector3d& q0, Eigen::Vector3d* q_out)
      : p_(problem), q0_(q0), q_out_(q_out) {}

  bool withSigma() const { return p_.sigma_min_m > 0.0; }

  bool get_nlp_info(Index& n, Index& m, Index& nnz_jac_g, Index& nnz_h_lag,
                    IndexStyleEnum& index_style) override {
    n = 3;
    m = withSigma() ? 3 : 0;
    nnz_jac_g = withSigma() ? 4 : 0;
    nnz_h_lag = 6;
    index_style = C_STYLE;
    return true;
  }

  bool get_bounds_info(Index, Number* x_l, Number* x_u, Index m, Number* g_l,
                       Number* g_u) override {
    for (int k = 0; k < 3; ++k) {
      x_l[k] = p_.leg.q_min_rad(k);
      x_u[k] = p_.leg.q_max_rad(k);
    }
    const Eigen::Vector3d lower = sigmaConstraintLower(p_.leg, p_.sigma_min_m);
    for (int i = 0; i < m; ++i) {
      g_l[i] = lower(i);
      g_u[i] = kInfinity;
    }
    return true;
  }

  bool get_starting_point(Index, bool init_x, Number* x, bool init_z, Number*, Number*, Index,
                          bool init_lambda, Number*) override {
    if (init_z || init_lambda) return false;  // primal starts only
    if (init_x) std::copy(q0_.data(), q0_.data() + 3, x);
    return true;
  }

  Eigen::Vector3d residual(const Number* x) const {
    return footPosition(p_.leg, jointsAt(x, 0)) - p_.p_H;
  }

  bool eval_f(Index, const Number* x, bool, Number& obj_value) override {
    obj_value = 0.5 * residual(x).squaredNorm();
    return true;
  }

  bool eval_grad_f(Index, const Number* x, bool, Number* grad_f) override {
    const Eigen::Vector3d g = footJacobian(p_.leg, jointsAt(x, 0)).transpose() * residual(x);
    std::copy(g.data(), g.data() + 3, grad_f);
    return true;
  }

  bool eval_g(Index, const Number* x, bool, Index m, Number* g) override {
    if (m == 0) return true;
    const Eigen::Vector3d c = sigmaConstraints(p_.leg, jointsAt(x, 0), p_.sigma_min_m).value;
    std::copy(c.data(), c.data() + 3, g);
    return true;
  }

  bool eval_jac_g(Index, const Number* x, bool, Index m, Index, Index* iRow, Index* jCol,
                  Number* values) override {
    if (m == 0) return true;
    if (values == nullptr) {
      const int rows[4] = {0, 0, 1, 2}, cols[4] = {1, 2, 2, 2};
      std::copy(rows, rows + 4, iRow);
      std::copy(cols, cols + 4, jCol);
      return true;
    }
    const Eigen::Matrix3d G = sigmaConstraints(p_.leg, jointsAt(x, 0), p_.sigma_min_m).gradient;
    values[0] = G(0, 1);
    values[1] = G(0, 2);
    values[2] = G(1, 2);
    values[3] = G(2, 2);
    return true;
  }

  bool eval_h(Index, const Number* x, bool, Number obj_factor, Index m, const Number* lambda, bool,
              Index, Index* iRow, Index* jCol, Number* values) override {
    if (values == nullptr) {
      std::copy(kLowerRow, kLowerRow + 6, iRow);
      std::copy(kLowerCol, kLowerCol + 6, jCol);
      return true;
    }
    const Eigen::Vector3d q = jointsAt(x, 0);
    const Eigen::Vector3d res = residual(x);
    const Eigen::Matrix3d J = footJacobian(p_.leg, q);
    const std::array<Eigen::Matrix3d, 3> H = footHessians(p_.leg, q);
    // Gauss-Newton term plus the residual-weighted FK curvature: exact.
    Eigen::Matrix3d block =
        obj_factor * (J.transpose() * J + res(0) * H[0] + res(1) * H[1] + res(2) * H[2]);
    if (m > 0) {
      const SigmaConstraints c = sigmaConstraints(p_.leg, q, p_.sigma_min_m);
      for (int i = 0; i < 3; ++i) block += lambda[i] * c.hessian[i];
    }
    for (int t = 0; t < 6; ++t) values[t] = block(kLowerRow[t], kLowerCol[t]);
    return true;
  }

  void finalize_solution(Ipopt::SolverReturn, Index, const Number* x, const Number*, const Number*,
                         Index, const Number*, const Number*, Number, const Ipopt::IpoptData*,
                         Ipopt::IpoptCalculatedQuantities*) override {
    *q_out_ = jointsAt(x, 0);
  }

 private:
  const NearestProblem& p_;
  Eigen::Vector3d q0_;
  Eigen::Vector3d* q_out_;
};

// A feasible point for a cold start: a short r and each q_j the IK solution
// on home's branch (home where there is none).
IpoptIterate coldStart(const SegmentProblem& problem) {
  // Short enough that the IK of every sample exists near home.
  constexpr double kColdStartFraction = 1e-3;
  const double r0 = kColdStartFraction * problem.r_upper_m;
  IpoptIterate start;
  start.x.assign(1 + 3 * problem.points(), 0.0);
  start.x[0] = r0;
  for (int j = 0; j < problem.points(); ++j) {
    const Eigen::Vector3d p =
        problem.p0_H + problem.fractions[static_cast<std::size_t>(j)] * r0 * problem.direction_H;
    Eigen::Vector3d q = problem.leg.home_rad;
    for (const IkSolution& s : inverseKinematics(problem.leg, p, &problem.leg.home_rad)) {
      if (s.within_limits && onBranch(s, problem.branch)) {
        q = s.q_rad;
        break;
      }
    }
    for (int k = 0; k < 3; ++k) start.x[1 + 3 * j + k] = q(k);
  }
  return start;
}

// Largest violation of the segment problem's constraints at x (FK residual
// [m], joint bounds [rad], branch and sigma constraints).
double segmentViolation(const SegmentProblem& problem, const std::vector<double>& x) {
  double worst = std::max({0.0, -x[0], x[0] - problem.r_upper_m});
  const Eigen::Vector3d lower = sigmaConstraintLower(problem.leg, problem.sigma_min_m);
  for (int j = 0; j < problem.points(); ++j) {
    const Eigen::Vector3d q = jointsAt(x.data(), 1 + 3 * j);
    const double s = problem.fractions[static_cast<std::size_t>(j)];
    const Eigen::Vector3d target = problem.p0_H + s * x[0] * problem.direction_H;
    worst = std::max(worst, (footPosition(problem.leg, q) - target).cwiseAbs().maxCoeff());
    worst = std::max(worst, (problem.leg.q_min_rad - q).maxCoeff());
    worst = std::max(worst, (q - problem.leg.q_max_rad).maxCoeff());
    worst = std::max(worst, -branchConstraints(problem.leg, q, problem.branch).value.minCoeff());
    if (problem.sigma_min_m > 0.0)
      worst = std::max(
          worst, (lower - sigmaConstraints(problem.leg, q, problem.sigma_min_m).value).maxCoeff());
  }
  return worst;
}

}  // namespace

struct IpoptSession::Impl {
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app;
  // Kept between solves: a problem of the same structure is re-solved with
  // ReOptimizeTNLP, which reuses Ipopt's and MUMPS' set-up (most of the cost
  // of a small problem's solve).
  Ipopt::SmartPtr<SegmentTnlp> segment;
  // The options that Ipopt reads when it builds its algorithm (OptimizeTNLP),
  // not on a re-solve: a change needs a rebuild.
  std::string built_mode;
};

IpoptSession::IpoptSession(int max_iterations) : impl_(std::make_unique<Impl>()) {
  impl_->app = IpoptApplicationFactory();
  Ipopt::OptionsList& options = *impl_->app->Options();
  options.SetIntegerValue("print_level", 0);
  options.SetStringValue("sb", "yes");  // no banner
  options.SetIntegerValue("max_iter", max_iterations);
  options.SetNumericValue("tol", 1e-10);
  options.SetNumericValue("constr_viol_tol", 1e-10);  // [m]
  // Bounds are kept exactly (not relaxed by 1e-8) and starting points are
  // moved only slightly inside them: r is in metres and often below 1 cm, so
  // the default absolute push of 0.01 would move a cold start far from its
  // feasible r.
  options.SetNumericValue("bound_relax_factor", 0.0);
  options.SetNumericValue("bound_push", 1e-8);
  options.SetNumericValue("bound_frac", 1e-8);
  // Warm starts (when multipliers are given) start close to the bounds.
  options.SetNumericValue("warm_start_bound_push", 1e-9);
  options.SetNumericValue("warm_start_mult_bound_push", 1e-9);
  // An empty options stream: an ipopt.opt in the working folder is not read.
  std::istringstream no_options;
  impl_->app->Initialize(no_options);
}

IpoptSession::~IpoptSession() = default;

std::vector<double> uniformFractions(int segment_samples) {
  std::vector<double> s(static_cast<std::size_t>(segment_samples) + 1);
  for (int j = 0; j <= segment_samples; ++j)
    s[static_cast<std::size_t>(j)] = static_cast<double>(j) / segment_samples;
  return s;
}

IpoptIterate resampled(const SegmentProblem& from, const IpoptIterate& solution,
                       const SegmentProblem& to) {
  IpoptIterate start;
  start.x.assign(1 + 3 * to.points(), 0.0);
  start.x[0] = solution.x[0];
  const std::vector<double>& f = from.fractions;
  for (int j = 0; j < to.points(); ++j) {
    const double s = to.fractions[static_cast<std::size_t>(j)];
    const std::size_t hi = static_cast<std::size_t>(std::clamp<long>(
        std::upper_bound(f.begin(), f.end(), s) - f.begin(), 1, static_cast<long>(f.size()) - 1));
    const std::size_t lo = hi - 1;
    const double w = f[hi] > f[lo] ? std::clamp((s - f[lo]) / (f[hi] - f[lo]), 0.0, 1.0) : 0.0;
    for (int k = 0; k < 3; ++k) {
      start.x[1 + 3 * j + k] =
          (1.0 - w) * solution.x[1 + 3 * lo + k] + w * solution.x[1 + 3 * hi + k];
    }
  }
  return start;
}

SolveSummary IpoptSession::solve(const SegmentProblem& problem, const IpoptIterate& start,
                                 IpoptIterate* solution) {
  const IpoptIterate cold = start.empty() ? coldStart(problem) : IpoptIterate{};
  const IpoptIterate& from = start.empty() ? cold : start;
  // A warm start passes the neighbour's multipliers too: about a third of the
  // iterations of a primal-only warm start.
  const bool dual_start = !from.z_L.empty() && !from.lambda.empty();
  // From a cold start the linear objective lets the adaptive barrier update
  // take steps far past r_max, from which Ipopt does not recover; the monotone
  // (Fiacco-McCormick) update keeps the iterates central. Near a solution the
  // adaptive update converges in a few iterations.
  const std::string mu_strategy = start.empty() ? "monotone" : "adaptive";
  const std::string mode = mu_strategy + (dual_start ? "+dual" : "");
  impl_->app->Options()->SetStringValue("warm_start_init_point", dual_start ? "yes" : "no");
  impl_->app->Options()->SetStringValue("mu_strategy", mu_strategy);
  const bool reuse = IsValid(impl_->segment) && impl_->segment->sameStructure(problem) &&
                     impl_->built_mode == mode;
  if (!reuse) {
    impl_->segment = new SegmentTnlp;
    impl_->built_mode = mode;
  }
  impl_->segment->set(problem, &from, solution);
  solution->x.clear();
  const Ipopt::SmartPtr<Ipopt::TNLP> tnlp = GetRawPtr(impl_->segment);
  const Ipopt::ApplicationReturnStatus status =
      reuse ? impl_->app->ReOptimizeTNLP(tnlp) : impl_->app->OptimizeTNLP(tnlp);
  SolveSummary summary;
  summary.status = statusName(status);
  if (Ipopt::SmartPtr<Ipopt::SolveStatistics> stats = impl_->app->Statistics(); IsValid(stats))
    summary.iterations = stats->IterationCount();
  summary.usable = usableStatus(status) && !solution->x.empty() &&
                   segmentViolation(problem, solution->x) <= kCheckTolerance;
  if (usableStatus(status) && !summary.usable) summary.status += " (solution check failed)";
  return summary;
}

SolveSummary IpoptSession::solve(const NearestProblem& problem, const Eigen::Vector3d& q0,
                                 Eigen::Vector3d* q_solution) {
  impl_->app->Options()->SetStringValue("warm_start_init_point", "no");
  *q_solution = Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
  Ipopt::SmartPtr<Ipopt::TNLP> tnlp = new NearestTnlp(problem, q0, q_solution);
  impl_->segment = nullptr;  // the application now holds another problem
  const Ipopt::ApplicationReturnStatus status = impl_->app->OptimizeTNLP(tnlp);
  SolveSummary summary;
  summary.status = statusName(status);
  if (Ipopt::SmartPtr<Ipopt::SolveStatistics> stats = impl_->app->Statistics(); IsValid(stats))
    summary.iterations = stats->IterationCount();
  summary.usable = usableStatus(status) && q_solution->allFinite();
  return summary;
}

}  // namespace quadtrack::verify
