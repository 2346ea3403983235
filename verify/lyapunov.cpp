#include "quadtrack/verify/lyapunov.hpp"
#include "quadtrack/common/random.hpp"

#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <exception>
#include <limits>
#include <nlopt.hpp>
#include <random>
#include <thread>
#include <vector>

#include "quadtrack/common/parallel.hpp"
#include "quadtrack/common/param_error.hpp"
#include "quadtrack/mpi/mpi.hpp"
#include "quadtrack/verify/certify.hpp"

namespace quadtrack::verify {

namespace {

constexpr long kChunkSize = 8192;              // samples per work unit (and RNG stream)
constexpr int kMaxRejections = 100000;         // draws per sample for the sigma_min region
constexpr double kInitialStepFraction = 0.05;  // COBYLA's first step, of each range

// SplitMix64: independent seeds for the streams of one user seed.
std::uint64_t mixSeed(std::uint64_t seed, std::uint64_t stream) {
  std::uint64_t z = seed + 0x9e3779b97f4a7c15ULL * (stream + 1);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

int threadCount(const LyapunovSearch& search) {
  if (search.jobs > 0) return search.jobs;
  return std::max(1u, std::thread::hardware_concurrency());
}

bool inRegion(const LyapunovRegion& region, const LyapunovState& s) {
  return !(region.exclude_clamped && s.clamped);
}

// No joint configuration of the limits reaches the region's sigma_min (the
// largest one drawn is best_sigma_m): thrown by RegionSampler::draw, caught
// per work item and passed on with the item's result, so that every MPI rank
// reports it (and the same one: the lowest item's), not only the rank that drew.
struct SigmaUnreachable {
  double best_sigma_m;
};

ParamError sigmaUnreachableError(const LyapunovRegion& region, double best_sigma_m) {
  return ParamError(fields::keyOf(&LyapunovRegion::sigma_min_m),
                    "a value that joint configurations within the limits reach (the largest "
                    "sigma_min in " +
                        std::to_string(kMaxRejections) + " random ones is " +
                        formatNumber(best_sigma_m) + " m/rad)",
                    formatNumber(region.sigma_min_m));
}

// A state of the region from a random stream.
class RegionSampler {
 public:
  RegionSampler(const LegParams& leg, const LyapunovRegion& region, std::uint64_t seed)
      : leg_(leg), region_(region), rng_(seed) {}

  // v is drawn (uniform in the ball of radius target_speed) only for a moving
  // target: a fixed target's stream, and so its samples, stay as they were.
  void draw(Eigen::Vector3d* q, Eigen::Vector3d* p_d, Eigen::Vector3d* v) {
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    double best_sigma = 0.0;
    for (int attempt = 0;; ++attempt) {
      for (int i = 0; i < 3; ++i)
        (*q)(i) = leg_.q_min_rad(i) + unit(rng_) * (leg_.q_max_rad(i) - leg_.q_min_rad(i));
      if (region_.sigma_min_m <= 0.0) break;
      const double sigma = legKinematics(leg_, *q).sigmaMin();
      if (sigma >= region_.sigma_min_m) break;
      best_sigma = std::max(best_sigma, sigma);
      if (attempt == kMaxRejections) throw SigmaUnreachable{best_sigma};
    }
    // Uniform in the ball, away from e = 0.
    std::normal_distribution<double> normal;
    Eigen::Vector3d u = drawVector<3>(normal, rng_);
    while (u.norm() == 0.0) u = drawVector<3>(normal, rng_);
    const double rho = std::max({LyapunovRegion::kMinErrorFraction * region_.radius_m,
                                 region_.error_min_m.value_or(0.0),
                                 std::cbrt(unit(rng_)) * region_.radius_m});
    *p_d = footPosition(leg_, *q) + rho * u.normalized();
    *v = Eigen::Vector3d::Zero();
    if (region_.target_speed_m_s > 0.0) {
      Eigen::Vector3d w = drawVector<3>(normal, rng_);
      while (w.norm() == 0.0) w = drawVector<3>(normal, rng_);
      *v = std::cbrt(unit(rng_)) * region_.target_speed_m_s * w.normalized();
    }
  }

 private:
  const LegParams& leg_;
  const LyapunovRegion& region_;
  std::mt19937_64 rng_;
};

struct Candidate {
  double ratio;
  long index;
  Eigen::Vector3d q, p_d, v = Eigen::Vector3d::Zero();
};

bool better(const Candidate& a, const Candidate& b) {
  return a.ratio != b.ratio ? a.ratio > b.ratio : a.index < b.index;
}

// What one chunk of samples found.
struct ChunkResult {
  std::optional<double> unreachable_sigma_m;  // SigmaUnreachable's, when thrown
  long excluded = 0;
  long violations = 0;
  fields::EnumCounts<DecreaseCause> by_cause;
  double continuous_worst_rate = -std::numeric_limits<double>::infinity();
  std::vector<Candidate> top;  // the best, at most `keep`, best first
};

// A chunk's result as the doubles MPI gathers (every count is exact below 2^53).
std::vector<double> pack(const ChunkResult& r) {
  std::vector<double> v = {r.unreachable_sigma_m ? 1.0 : 0.0, r.unreachable_sigma_m.value_or(0.0),
                           static_cast<double>(r.excluded), static_cast<double>(r.violations)};
  for (long count : r.by_cause.counts) v.push_back(static_cast<double>(count));
  v.push_back(r.continuous_worst_rate);
  for (const Candidate& c : r.top) {
    v.insert(v.end(), {c.ratio, static_cast<double>(c.index), c.q(0), c.q(1), c.q(2), c.p_d(0),
                       c.p_d(1), c.p_d(2), c.v(0), c.v(1), c.v(2)});
  }
  return v;
}

ChunkResult unpackChunk(const std::vector<double>& v) {
  ChunkResult r;
  if (v[0] != 0.0) r.unreachable_sigma_m = v[1];
  r.excluded = static_cast<long>(v[2]);
  r.violations = static_cast<long>(v[3]);
  std::size_t at = 4;
  for (long& count : r.by_cause.counts) count = static_cast<long>(v[at++]);
  r.continuous_worst_rate = v[at++];
  for (; at + 11 <= v.size(); at += 11) {
    r.top.push_back(Candidate{v[at], static_cast<long>(v[at + 1]),
                              Eigen::Vector3d(v[at + 2], v[at + 3], v[at + 4]),
                              Eigen::Vector3d(v[at + 5], v[at + 6], v[at + 7]),
                              Eigen::Vector3d(v[at + 8], v[at + 9], v[at + 10])});
  }
  return r;
}

void keepTop(std::vector<Candidate>* top, const Candidate& c, std::size_t keep) {
  if (keep == 0) return;
  if (top->size() == keep && !better(c, top->back())) return;
  top->insert(std::upper_bound(top->begin(), top->end(), c, better), c);
  if (top->size() > keep) top->pop_back();
}

// ---------------------------------------------------------------------------
// Optimisation: maximise the ratio over x = (q, v), v in [-1, 1]^3 mapped into
// the error ball (v / max(1, |v|), at least kMinErrorFraction of the radius and
// error_min), and for a moving target x[6..8] in [-1, 1]^3 mapped into the ball
// of velocities the same way.
struct Objective {
  const LegParams& leg;
  const ControllerParams& params;
  const LyapunovRegion& region;
  std::optional<LyapunovState> best;

  Eigen::Vector3d target(const double* x) const {
    Eigen::Vector3d v(x[3], x[4], x[5]);
    const double n = v.norm();
    const double rho_min = std::max(LyapunovRegion::kMinErrorFraction,
                                    region.error_min_m.value_or(0.0) / region.radius_m);
    if (n < rho_min)
      v = n > 0.0 ? Eigen::Vector3d(rho_min * v / n) : Eigen::Vector3d(rho_min, 0, 0);
    if (n > 1.0) v /= n;
    return footPosition(leg, Eigen::Vector3d(x[0], x[1], x[2])) + region.radius_m * v;
  }
  Eigen::Vector3d velocity(const double* x) const {
    if (!(region.target_speed_m_s > 0.0)) return Eigen::Vector3d::Zero();
    Eigen::Vector3d u(x[6], x[7], x[8]);
    if (u.norm() > 1.0) u /= u.norm();
    return region.target_speed_m_s * u;
  }

  double operator()(const double* x) {
    const LyapunovState s =
        evaluateState(leg, params, Eigen::Vector3d(x[0], x[1], x[2]), target(x), velocity(x));
    const bool feasible =
        inRegion(region, s) && (region.sigma_min_m <= 0.0 || s.sigma_min_m >= region.sigma_min_m);
    if (!feasible) return region.exclude_clamped && s.clamped ? -1.0 : s.ratio;
    if (!best || s.ratio > best->ratio) best = s;
    return s.ratio;
  }
};

double objectiveCallback(unsigned, const double* x, double*, void* data) {
  return (*static_cast<Objective*>(data))(x);
}

// sigma_min(J(q)) >= S as S - sigma_min <= 0 (NLopt's form), relative to S.
double sigmaCallback(unsigned, const double* x, double*, void* data) {
  const Objective& o = *static_cast<const Objective*>(data);
  const double sigma = legKinematics(o.leg, Eigen::Vector3d(x[0], x[1], x[2])).sigmaMin();
  return (o.region.sigma_min_m - sigma) / o.region.sigma_min_m;
}

// One local search; returns the best feasible state it evaluated (if any).
std::optional<LyapunovState> localSearch(const LegParams& leg, const ControllerParams& params,
                                         const LyapunovRegion& region, int max_evaluations,
                                         const Eigen::Vector3d& q0, const Eigen::Vector3d& p_d0,
                                         const Eigen::Vector3d& v0, bool* failed) {
  Objective objective{leg, params, region, std::nullopt};
  const unsigned dims = region.target_speed_m_s > 0.0 ? 9 : 6;
  nlopt::opt opt(nlopt::LN_COBYLA, dims);
  std::vector<double> lower(dims, -1.0), upper(dims, 1.0), step(dims, kInitialStepFraction * 2.0);
  for (int i = 0; i < 3; ++i) {
    lower[i] = leg.q_min_rad(i);
    upper[i] = leg.q_max_rad(i);
    step[i] = kInitialStepFraction * (upper[i] - lower[i]);
  }
  opt.set_lower_bounds(lower);
  opt.set_upper_bounds(upper);
  opt.set_initial_step(step);
  opt.set_max_objective(objectiveCallback, &objective);
  if (region.sigma_min_m > 0.0) opt.add_inequality_constraint(sigmaCallback, &objective, 0.0);
  opt.set_maxeval(max_evaluations);
  opt.set_xtol_rel(1e-10);
  const Eigen::Vector3d v = (p_d0 - footPosition(leg, q0)) / region.radius_m;
  std::vector<double> x = {q0(0), q0(1), q0(2), v(0), v(1), v(2)};
  if (dims == 9) {
    const Eigen::Vector3d u = v0 / region.target_speed_m_s;
    x.insert(x.end(), {u(0), u(1), u(2)});
  }
  for (unsigned i = 0; i < dims; ++i) x[i] = std::clamp(x[i], lower[i], upper[i]);
  double value = 0.0;
  *failed = false;
  try {
    opt.optimize(x, value);
  } catch (const std::exception&) {
    *failed = true;  // roundoff or similar: the states evaluated so far still count
  }
  if (objective.best) objective.best->found_by = FoundBy::kOptimisation;
  return objective.best;
}

// States where the paper's argument does not apply, probed on purpose: each
// joint at each of its limits with the error along that joint's column of J
// (the motion the clamp blocks), and the elbow stretched or folded (sin theta3
// = 0) with the error along J's left singular vector of sigma_min = 0 (which the
// damped law cannot move). Only states of the region are kept.
std::vector<Candidate> probeStates(const LegParams& leg, const LyapunovRegion& region,
                                   std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> unit(0.25, 0.75);  // away from the other limits
  const double rho = 0.5 * region.radius_m;
  const auto interior = [&] {
    Eigen::Vector3d q;
    for (int i = 0; i < 3; ++i)
      q(i) = leg.q_min_rad(i) + unit(rng) * (leg.q_max_rad(i) - leg.q_min_rad(i));
    return q;
  };
  std::vector<Candidate> probes;
  const auto add = [&](const Eigen::Vector3d& q, const Eigen::Vector3d& e) {
    if (region.sigma_min_m > 0.0 && legKinematics(leg, q).sigmaMin() < region.sigma_min_m) return;
    probes.push_back(Candidate{0.0, static_cast<long>(probes.size()), q, footPosition(leg, q) + e});
  };
  for (int i = 0; i < 3; ++i) {
    for (int side = 0; side < 2; ++side) {
      Eigen::Vector3d q = interior();
      q(i) = side == 0 ? leg.q_min_rad(i) : leg.q_max_rad(i);
      const Eigen::Vector3d column = footJacobian(leg, q).col(i);
      if (column.norm() > 0.0) add(q, (side == 0 ? -rho : rho) * column.normalized());
    }
  }
  for (double theta3 : {0.0, M_PI, -M_PI}) {
    Eigen::Vector3d q = interior();
    q(2) = theta3 - leg.theta_offset_rad(2);
    if (q(2) < leg.q_min_rad(2) || q(2) > leg.q_max_rad(2)) continue;
    const Eigen::JacobiSVD<Eigen::Matrix3d> svd(footJacobian(leg, q), Eigen::ComputeFullU);
    add(q, rho * svd.matrixU().col(2));
  }
  return probes;
}

}  // namespace

const char* causeName(DecreaseCause cause) { return fields::nameOf(cause); }

void validate(const LyapunovRegion& region) {
  fields::validate(region, "");
  // The same cross-field checks as the certifier's region (certify.hpp).
  CertifyRegion c;
  static_cast<StateRegion&>(c) = region;
  validate(c);
}

LyapunovRegion resolveRegion(const LegParams& leg, const ControllerParams& params,
                             const LyapunovRegion& region) {
  LyapunovRegion r = region;
  if (r.error_min_m) return r;
  CertifyRegion c;
  static_cast<StateRegion&>(c) = region;
  r.error_min_m = resolveRegion(leg, params, c).error_min_m;
  return r;
}

void validate(const LyapunovSearch& search) { fields::validate(search, ""); }

LyapunovState evaluateState(const LegParams& leg, const ControllerParams& params,
                            const Eigen::Vector3d& q_rad, const Eigen::Vector3d& p_d_H,
                            const Eigen::Vector3d& pdot_d_H) {
  LyapunovState s;
  s.q_rad = q_rad;
  s.p_d_H = p_d_H;
  s.pdot_d_H = pdot_d_H;
  const LegKinematics kin = legKinematics(leg, q_rad);
  s.e_H = p_d_H - kin.p_HF;
  s.V_before = lyapunov(params.K, s.e_H);
  const ControlCommand cmd = controlLaw(params, kin.J_HF_q, kin.sigmaMin(), s.e_H, pdot_d_H);
  s.vdot = s.e_H.dot(params.K * (pdot_d_H - kin.J_HF_q * cmd.qdot_rad_s));  // eq. (15)
  // The walk's target: p_d + t pdot_d from t = 0 (a fixed one: fixedTarget).
  const FootTrajectory target =
      pdot_d_H.isZero(0.0) ? fixedTarget(p_d_H) : FootTrajectory([p_d_H, pdot_d_H](double t) {
        return FootTarget{p_d_H + t * pdot_d_H, pdot_d_H};
      });
  s.q_next_rad = integrateStep(leg, params, q_rad, 0.0, target, &s.clamped);
  s.e_next_H = p_d_H + params.dt_s * pdot_d_H - footPosition(leg, s.q_next_rad);
  s.V_after = lyapunov(params.K, s.e_next_H);
  s.ratio = s.V_after / s.V_before;
  s.sigma_min_m = kin.sigmaMin();
  s.lambda_m = cmd.lambda_m;
  s.speed_limited = cmd.speed_limited;
  if (s.clamped) {
    s.cause = DecreaseCause::kJointLimit;
  } else if (kin.sigmaMin() < params.damping.sigma_threshold_m) {
    s.cause = DecreaseCause::kSingularJacobian;
  } else if (cmd.speed_limited) {
    s.cause = DecreaseCause::kSpeedLimit;
  } else {
    s.cause = DecreaseCause::kIntegration;
  }
  return s;
}

LyapunovReport verifyLyapunov(const LegParams& leg, const ControllerParams& params,
                              const LyapunovRegion& stated, const LyapunovSearch& search) {
  validate(leg);
  {
    // One step is checked: the simulated duration does not matter.
    ControllerParams one_step = params;
    one_step.duration_s = params.dt_s;
    validate(one_step);
  }
  validate(stated);
  validate(search);
  const LyapunovRegion region = resolveRegion(leg, params, stated);
  const int threads = threadCount(search);
  const std::size_t from_samples = static_cast<std::size_t>(search.starts + 1) / 2;

  // --- sampling -------------------------------------------------------------
  // Each MPI rank draws and checks its own chunks (round-robin) in `threads`
  // threads; the chunk results, gathered in chunk order, are the same on every
  // rank and for every rank count, and so is everything computed from them.
  const long chunks = (search.samples + kChunkSize - 1) / kChunkSize;
  if (mpi::size() > chunks)
    throw ParamError("mpirun -np",
                     "at most " + std::to_string(chunks) + " ranks for " +
                         std::to_string(search.samples) + " samples (one chunk of " +
                         std::to_string(kChunkSize) + " samples each at least; --samples)",
                     std::to_string(mpi::size()) + " ranks");
  std::vector<std::vector<double>> mine(static_cast<std::size_t>(chunks));
  parallelFor(static_cast<int>(chunks), threads, [&](int chunk) {
    if (!mpi::owns(chunk)) return;
    const long c = chunk;
    RegionSampler sampler(leg, region, mixSeed(search.seed, static_cast<std::uint64_t>(c)));
    ChunkResult r;
    const long end = std::min(search.samples, (c + 1) * kChunkSize);
    const std::size_t keep = std::max<std::size_t>(from_samples, 1);
    try {
      for (long i = c * kChunkSize; i < end; ++i) {
        Eigen::Vector3d q, p_d, v;
        sampler.draw(&q, &p_d, &v);
        const LyapunovState s = evaluateState(leg, params, q, p_d, v);
        if (!inRegion(region, s)) {
          ++r.excluded;
          continue;
        }
        r.continuous_worst_rate = std::max(r.continuous_worst_rate, s.vdot / s.V_before);
        if (s.ratio >= 1.0) {
          ++r.violations;
          ++r.by_cause[s.cause];
        }
        keepTop(&r.top, Candidate{s.ratio, i, q, p_d, v}, keep);
      }
    } catch (const SigmaUnreachable& e) {
      r = ChunkResult{};
      r.unreachable_sigma_m = e.best_sigma_m;
    }
    mine[static_cast<std::size_t>(c)] = pack(r);
  });
  std::vector<ChunkResult> results;
  for (const std::vector<double>& v : mpi::allGather(static_cast<int>(chunks), mine)) {
    results.push_back(unpackChunk(v));
    if (results.back().unreachable_sigma_m)
      throw sigmaUnreachableError(region, *results.back().unreachable_sigma_m);
  }

  LyapunovReport report;
  report.samples = search.samples;
  report.starts = search.starts;
  report.continuous_worst_rate = -std::numeric_limits<double>::infinity();
  std::vector<Candidate> top;
  for (const ChunkResult& r : results) {
    report.excluded += r.excluded;
    report.sampling_violations += r.violations;
    report.violations_by_cause += r.by_cause;
    report.continuous_worst_rate = std::max(report.continuous_worst_rate, r.continuous_worst_rate);
    for (const Candidate& c : r.top) keepTop(&top, c, std::max<std::size_t>(from_samples, 1));
  }
  if (!top.empty()) {
    LyapunovState s = evaluateState(leg, params, top.front().q, top.front().p_d, top.front().v);
    s.found_by = FoundBy::kSampling;
    report.sampling_worst_ratio = s.ratio;
    report.worst = s;
    report.worst_ratio = s.ratio;
  }

  // --- probes -------------------------------------------------------------
  const std::vector<Candidate> probes = probeStates(leg, region, mixSeed(search.seed, ~0ULL));
  report.probes = static_cast<int>(probes.size());
  for (const Candidate& c : probes) {
    LyapunovState s = evaluateState(leg, params, c.q, c.p_d);
    if (!inRegion(region, s)) continue;
    s.found_by = FoundBy::kProbe;
    report.probe_worst_ratio = std::max(report.probe_worst_ratio, s.ratio);
    if (!report.worst || s.ratio > report.worst->ratio) {
      report.worst = s;
      report.worst_ratio = s.ratio;
    }
  }

  // --- optimisation: from the worst samples, random states and the probes ----
  const long tasks = search.starts + static_cast<long>(probes.size());
  // Over the MPI ranks as the chunks are: each start's best state travels as
  // (q, p_d) and is evaluated again (evaluateState is a function of them alone),
  // as [sigma unreachable, its best sigma, NLopt failed, found, q, p_d].
  std::vector<std::vector<double>> started(static_cast<std::size_t>(tasks));
  parallelFor(static_cast<int>(tasks), threads, [&](int task) {
    if (!mpi::owns(task)) return;
    const long k = task;
    Eigen::Vector3d q0, p_d0, v0 = Eigen::Vector3d::Zero();
    std::vector<double>& out = started[static_cast<std::size_t>(k)];
    if (k >= search.starts) {
      q0 = probes[static_cast<std::size_t>(k - search.starts)].q;
      p_d0 = probes[static_cast<std::size_t>(k - search.starts)].p_d;
    } else if (static_cast<std::size_t>(k) < std::min(from_samples, top.size())) {
      q0 = top[static_cast<std::size_t>(k)].q;
      p_d0 = top[static_cast<std::size_t>(k)].p_d;
      v0 = top[static_cast<std::size_t>(k)].v;
    } else {
      RegionSampler sampler(leg, region, mixSeed(~search.seed, static_cast<std::uint64_t>(k)));
      try {
        sampler.draw(&q0, &p_d0, &v0);
      } catch (const SigmaUnreachable& e) {
        out = {1.0, e.best_sigma_m, 0.0, 0.0};
        return;
      }
    }
    bool start_failed = false;
    const std::optional<LyapunovState> best =
        localSearch(leg, params, region, search.max_evaluations, q0, p_d0, v0, &start_failed);
    out = {0.0, 0.0, start_failed ? 1.0 : 0.0, best ? 1.0 : 0.0};
    if (best) {
      out.insert(out.end(), {best->q_rad(0), best->q_rad(1), best->q_rad(2), best->p_d_H(0),
                             best->p_d_H(1), best->p_d_H(2), best->pdot_d_H(0), best->pdot_d_H(1),
                             best->pdot_d_H(2)});
    }
  });
  const std::vector<std::vector<double>> all = mpi::allGather(static_cast<int>(tasks), started);
  for (long k = 0; k < tasks; ++k) {
    const std::vector<double>& v = all[static_cast<std::size_t>(k)];
    if (v[0] != 0.0) throw sigmaUnreachableError(region, v[1]);
    report.optimisation_failures += v[2] != 0.0 ? 1 : 0;
    if (v[3] == 0.0) continue;
    LyapunovState s = evaluateState(leg, params, Eigen::Vector3d(v[4], v[5], v[6]),
                                    Eigen::Vector3d(v[7], v[8], v[9]), Eigen::Vector3d(v[10], v[11], v[12]));
    s.found_by = FoundBy::kOptimisation;
    report.optimisation_worst_ratio = std::max(report.optimisation_worst_ratio, s.ratio);
    if (!report.worst || s.ratio > report.worst->ratio) {
      report.worst = s;
      report.worst_ratio = s.ratio;
    }
  }
  if (!report.worst) {
    // Nothing was checked: "holds" would be vacuous.
    throw ParamError(fields::keyOf(&LyapunovRegion::exclude_clamped),
                     "a region in which some state's step stays off the joint limits",
                     "all " + std::to_string(report.excluded) + " sampled states, every probe "
                     "and every optimisation start hit a limit at dt = " +
                         formatNumber(params.dt_s) + " s");
  }
  report.holds = report.sampling_violations == 0 && report.probe_worst_ratio < 1.0 &&
                 report.optimisation_worst_ratio < 1.0;
  return report;
}

MaxDtResult findMaxDt(const LegParams& leg, const ControllerParams& params,
                      const LyapunovRegion& region, const LyapunovSearch& search) {
  MaxDtResult result;
  result.violated_dt_s = std::numeric_limits<double>::quiet_NaN();
  ControllerParams at = params;
  const auto holdsAt = [&](double dt) {
    at.dt_s = dt;
    // A moving target's annulus is dt's own when not stated; a dt whose
    // second-order bound leaves none has no claim that could hold.
    if (region.target_speed_m_s > 0.0 && !region.error_min_m &&
        !errorMinBound(leg, at, region.sigma_min_m, region.target_speed_m_s, 0.0)) {
      ++result.runs;
      if (std::isnan(result.violated_dt_s) || dt < result.violated_dt_s) result.violated_dt_s = dt;
      return false;
    }
    const LyapunovReport r = verifyLyapunov(leg, at, region, search);
    ++result.runs;
    if (!r.holds && (std::isnan(result.violated_dt_s) || dt < result.violated_dt_s)) {
      result.violated_dt_s = dt;
      result.violation = r.worst;
    }
    return r.holds;
  };
  double good = 0.0, bad = 0.0;
  if (holdsAt(params.dt_s)) {
    good = params.dt_s;
    for (int k = 0; k < MaxDtResult::kMaxDoublings; ++k) {
      if (!holdsAt(2.0 * good)) {
        bad = 2.0 * good;
        break;
      }
      good *= 2.0;
    }
    if (bad == 0.0) {
      result.max_dt_s = good;
      result.note = "decrease held at every dt tried, up to " + formatNumber(good) + " s";
      return result;
    }
  } else {
    bad = params.dt_s;
    for (int k = 0; k < MaxDtResult::kMaxHalvings; ++k) {
      if (holdsAt(0.5 * bad)) {
        good = 0.5 * bad;
        break;
      }
      bad *= 0.5;
    }
    if (good == 0.0) {
      result.note = "violated at every dt tried, down to " + formatNumber(bad) +
                    " s: the violation does not come from the integration step (cause: " +
                    (result.violation ? causeName(result.violation->cause) : "unknown") + ")";
      return result;
    }
  }
  while (bad / good - 1.0 > MaxDtResult::kRelativePrecision) {
    const double mid = 0.5 * (good + bad);
    (holdsAt(mid) ? good : bad) = mid;
  }
  result.max_dt_s = good;
  result.note = "bisection between " + formatNumber(good) + " s (held) and " + formatNumber(bad) +
                " s (violated)";
  return result;
}

}  // namespace quadtrack::verify
