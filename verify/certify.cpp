#include "quadtrack/verify/certify.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <nlohmann/json.hpp>
#include <thread>

#include "quadtrack/common/parallel.hpp"
#include "quadtrack/common/param_error.hpp"
#include "verify/certificate_format.hpp"
#include "verify/step_enclosure.hpp"

namespace quadtrack::verify {

namespace {

using iv::Interval;

constexpr int kBatch = 2048;          // boxes enclosed between two merges (fixed: the tree
                                      // does not depend on the thread count)
constexpr int kChunk = 32;            // boxes per parallelFor index
constexpr double kMinWidth = 1e-9;    // a box narrower than this in every weighted
                                      // coordinate is not split further
constexpr long kSigmaBoxes = 200000;  // boxes of the region-emptiness pre-pass

enum NodeKind : std::uint8_t { kPending, kSplit, kProvedLeaf, kExcludedLeaf, kUndecidedLeaf };

struct Node {
  std::int32_t first_child = -1;
  std::uint8_t kind = kPending;
  std::uint8_t detail = 0;  // split dimension, or the BoxOutcome of a leaf
  double bound = 0.0;       // proved leaves: bound on V_after / V_before
};

struct Work {
  std::int32_t node;
  int depth;
  StateBox box;
};

int threadCount(int jobs) {
  return jobs > 0 ? jobs : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
}

// How well a bisection went: the worse half's relative decrease beyond the
// margin (+inf for a half proved or outside the region).
double childScore(const StepModel& model, const StateBox& child) {
  const BoxEnclosure e = encloseStep(model, child);
  if (e.outcome == BoxOutcome::kProved || isExcluded(e.outcome))
    return std::numeric_limits<double>::infinity();
  if (e.outcome != BoxOutcome::kUndecidedBound) return -std::numeric_limits<double>::infinity();
  return std::isnan(e.decrease.lo) ? -std::numeric_limits<double>::infinity() : e.decrease.lo;
}

// The coordinate to bisect: the one whose halves' enclosures are best (the
// box whose bisection contributes most to the bound), among those not yet
// narrower than kMinWidth (q in rad, the face coordinates as they are, rho
// relative to the radius). Ties go to the widest. -1: too narrow everywhere.
int splitDimension(const StepModel& model, const StateBox& box, const BoxEnclosure& enclosure) {
  const double w1 = box.hi[1] - box.lo[1], w2 = box.hi[2] - box.lo[2];
  if (enclosure.outcome == BoxOutcome::kUndecidedDamping &&
      (enclosure.damping_at_q ||
       (enclosure.sigma_lo < model.sigma_min_m && std::max(w1, w2) > enclosure.growth_23))) {
    // Damping at q, or a box across the region's sigma boundary wider than
    // the step: cut it in q. sigma_min(J) depends on q2 and q3 only.
    if (std::max(w1, w2) >= kMinWidth) return w1 >= w2 ? 1 : 2;
  }
  int best = -1;
  double best_score = -std::numeric_limits<double>::infinity(), best_width = 0.0;
  for (int d = 0; d < kBoxDims; ++d) {
    const std::size_t k = static_cast<std::size_t>(d);
    const double width = (box.hi[k] - box.lo[k]) / (d == 5 ? model.radius_m : 1.0);
    if (width < kMinWidth) continue;
    StateBox left = box, right = box;
    left.hi[k] = right.lo[k] = splitPoint(box.lo[k], box.hi[k]);
    const double score = std::min(childScore(model, left), childScore(model, right));
    if (best < 0 || score > best_score || (score == best_score && width > best_width)) {
      best = d;
      best_score = score;
      best_width = width;
    }
  }
  return best;
}

struct Evaluated {
  BoxEnclosure enclosure;
  int split = -1;
  std::optional<Counterexample> counterexample;
};

// A state of the box (its centre) re-evaluated with the implementation; a
// counterexample when it lies in the region and violates the claim, and the
// enclosure at that point does not contradict it.
std::optional<Counterexample> probeCentre(const StepModel& model, const StateBox& box) {
  StateBox point = box;
  for (int d = 0; d < kBoxDims; ++d) {
    const double m = 0.5 * box.lo[static_cast<std::size_t>(d)] + 0.5 * box.hi[static_cast<std::size_t>(d)];
    point.lo[static_cast<std::size_t>(d)] = point.hi[static_cast<std::size_t>(d)] = m;
  }
  const double rho = point.lo[5];
  if (!(rho > 0.0)) return std::nullopt;
  const std::array<Interval, 3> c = faceVector(point);
  const Eigen::Vector3d q(point.lo[0], point.lo[1], point.lo[2]);
  const Eigen::Vector3d e = rho * Eigen::Vector3d(c[0].lo, c[1].lo, c[2].lo);
  if (e.norm() > model.radius_m) return std::nullopt;
  if (legKinematics(model.leg, q).sigmaMin() < model.sigma_min_m) return std::nullopt;
  const LyapunovState s = evaluateState(model.leg, model.controller, q, footPosition(model.leg, q) + e);
  if (model.exclude_clamped && s.clamped) return std::nullopt;
  if (!(s.ratio > 1.0 - model.margin)) return std::nullopt;
  Counterexample ce;
  ce.state = s;
  ce.state.found_by = "certify";
  const BoxEnclosure at = encloseStep(model, point);
  if (at.outcome == BoxOutcome::kProved || at.outcome == BoxOutcome::kUndecidedBound) {
    if (!(at.decrease.hi < 0.0)) return std::nullopt;  // not confirmed by the enclosure
    ce.ratio_lower_bound = (Interval(1.0) - Interval(model.margin) - Interval(at.decrease.hi)).lo;
  } else if (at.outcome == BoxOutcome::kUndecidedDamping || at.outcome == BoxOutcome::kUndecidedSpeed) {
    ce.ratio_lower_bound = std::numeric_limits<double>::quiet_NaN();
    ce.enclosure_note = std::string("the state's step uses a branch the enclosure does not cover (") +
                        outcomeName(at.outcome) + "); double precision only";
  } else {
    return std::nullopt;  // the enclosure puts the point outside the region
  }
  return ce;
}

std::array<StateBox, 6> rootBoxes(const LegParams& leg, double radius) {
  std::array<StateBox, 6> roots;
  for (int f = 0; f < 6; ++f) {
    StateBox& b = roots[static_cast<std::size_t>(f)];
    b.face = f;
    for (int i = 0; i < 3; ++i) {
      b.lo[static_cast<std::size_t>(i)] = leg.q_min_rad(i);
      b.hi[static_cast<std::size_t>(i)] = leg.q_max_rad(i);
    }
    b.lo[3] = b.lo[4] = -1.0;
    b.hi[3] = b.hi[4] = 1.0;
    b.lo[5] = 0.0;
    b.hi[5] = radius;
  }
  return roots;
}

// Throws when sigma_min(J(q)) < S on the whole joint box (an empty region).
void requireSigmaReachable(const LegParams& leg, double sigma_min) {
  if (sigma_min <= 0.0) return;
  std::vector<std::array<double, 6>> stack;
  std::array<double, 6> root{};
  for (int i = 0; i < 3; ++i) {
    root[static_cast<std::size_t>(i)] = leg.q_min_rad(i);
    root[static_cast<std::size_t>(3 + i)] = leg.q_max_rad(i);
  }
  stack.push_back(root);
  double upper = 0.0, found = 0.0;
  for (long n = 0; n < kSigmaBoxes && !stack.empty(); ++n) {
    const std::array<double, 6> b = stack.back();
    stack.pop_back();
    const enclosure_detail::V3 Q = {Interval(b[0], b[3]), Interval(b[1], b[4]), Interval(b[2], b[5])};
    const Interval s = enclosure_detail::sigmaMin(leg, enclosure_detail::kinematics(leg, Q));
    const Eigen::Vector3d mid(0.5 * (b[0] + b[3]), 0.5 * (b[1] + b[4]), 0.5 * (b[2] + b[5]));
    found = std::max(found, legKinematics(leg, mid).sigmaMin());
    if (found >= sigma_min) return;
    if (s.hi < sigma_min) {
      upper = std::max(upper, s.hi);
      continue;
    }
    int d = 0;
    for (int i = 1; i < 3; ++i)
      if (b[static_cast<std::size_t>(3 + i)] - b[static_cast<std::size_t>(i)] >
          b[static_cast<std::size_t>(3 + d)] - b[static_cast<std::size_t>(d)])
        d = i;
    const double m = 0.5 * (b[static_cast<std::size_t>(d)] + b[static_cast<std::size_t>(3 + d)]);
    std::array<double, 6> left = b, right = b;
    left[static_cast<std::size_t>(3 + d)] = m;
    right[static_cast<std::size_t>(d)] = m;
    stack.push_back(left);
    stack.push_back(right);
  }
  if (!stack.empty()) return;  // undecided: the search itself will tell
  throw ParamError("sigma_min_m",
                   "a bound that some joint configuration within the limits reaches (sigma_min(J) "
                   "is at most " + formatNumber(upper) + " m/rad over the joint box, " +
                       formatNumber(found) + " m/rad found): the region is empty",
                   formatNumber(sigma_min));
}

}  // namespace

const char* verdictName(Verdict verdict) {
  switch (verdict) {
    case Verdict::kCertified: return "certified";
    case Verdict::kRefuted: return "refuted";
    case Verdict::kUnknown: return "unknown";
  }
  return "unknown";
}

void validate(const CertifyRegion& region) {
  requirePositive("radius_m", region.radius_m);
  requireNonNegative("sigma_min_m", region.sigma_min_m);
  if (!(region.margin >= 0.0 && region.margin < 1.0))
    throw ParamError("margin", "a number in [0, 1)", formatNumber(region.margin));
}

void validate(const CertifySearch& search) {
  if (search.max_boxes < 1 || search.max_boxes > 2000000000L)
    throw ParamError("max_boxes", "an integer in [1, 2e9]", std::to_string(search.max_boxes));
  requirePositive("time_limit_s", search.time_limit_s);
  if (search.jobs < 0 || search.jobs > 256)
    throw ParamError("jobs", "an integer in [0, 256] (0: one per hardware thread)",
                     std::to_string(search.jobs));
}

CertifyReport certifyLyapunov(const LegParams& leg, const ControllerParams& controller,
                              const CertifyRegion& region, const CertifySearch& search) {
  const auto start = std::chrono::steady_clock::now();
  validate(leg);
  {
    ControllerParams one_step = controller;
    one_step.duration_s = controller.dt_s;
    validate(one_step);
  }
  validate(region);
  validate(search);
  requireSigmaReachable(leg, region.sigma_min_m);
  const StepModel model = makeStepModel(leg, controller, region.radius_m, region.sigma_min_m,
                                        region.margin, region.exclude_clamped);
  const int threads = threadCount(search.jobs);
  const auto elapsed = [&] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  };

  std::vector<Node> nodes(6);
  std::vector<Work> stack;
  const std::array<StateBox, 6> roots = rootBoxes(leg, region.radius_m);
  for (int f = 5; f >= 0; --f) stack.push_back(Work{f, 0, roots[static_cast<std::size_t>(f)]});

  CertifyReport report;
  report.worst_proved_bound = 0.0;
  double proved_volume = 0.0, excluded_volume = 0.0;
  const auto volume = [](int depth) { return std::ldexp(1.0 / 6.0, -depth); };
  const auto noteUndecided = [&](const Work& w, const char* reason, int reason_index) {
    ++report.undecided;
    ++report.undecided_by_reason[static_cast<std::size_t>(reason_index)];
    if (report.undecided_boxes.size() < CertifyReport::kMaxListed)
      report.undecided_boxes.push_back(UndecidedBox{w.box.lo, w.box.hi, w.box.face, reason});
  };

  std::vector<Work> batch;
  std::vector<Evaluated> results;
  while (!stack.empty() && !report.counterexample) {
    if (report.total >= search.max_boxes || elapsed() > search.time_limit_s) break;
    const std::size_t n = std::min<std::size_t>(
        {stack.size(), static_cast<std::size_t>(kBatch),
         static_cast<std::size_t>(search.max_boxes - report.total)});
    batch.assign(stack.end() - static_cast<std::ptrdiff_t>(n), stack.end());
    stack.resize(stack.size() - n);
    results.assign(n, Evaluated{});
    const int chunks = static_cast<int>((n + kChunk - 1) / kChunk);
    parallelFor(chunks, threads, [&](int chunk) {
      const std::size_t end = std::min(n, static_cast<std::size_t>(chunk + 1) * kChunk);
      for (std::size_t i = static_cast<std::size_t>(chunk) * kChunk; i < end; ++i) {
        Evaluated& r = results[i];
        r.enclosure = encloseStep(model, batch[i].box);
        if (!isUndecided(r.enclosure.outcome)) continue;
        r.split = splitDimension(model, batch[i].box, r.enclosure);
        r.counterexample = probeCentre(model, batch[i].box);
      }
    });
    report.total += static_cast<long>(n);

    // Merged in batch order, children pushed so the first is taken next.
    for (std::size_t i = 0; i < n; ++i) {
      const Work& w = batch[i];
      const Evaluated& r = results[i];
      Node& node = nodes[static_cast<std::size_t>(w.node)];
      if (r.counterexample && !report.counterexample) report.counterexample = r.counterexample;
      const BoxOutcome o = r.enclosure.outcome;
      if (o == BoxOutcome::kProved) {
        node.kind = kProvedLeaf;
        node.bound = r.enclosure.ratio_bound;
        ++report.proved;
        proved_volume += volume(w.depth);
        report.worst_proved_bound = std::max(report.worst_proved_bound, node.bound);
      } else if (isExcluded(o)) {
        node.kind = kExcludedLeaf;
        node.detail = static_cast<std::uint8_t>(o);
        ++report.excluded;
        ++report.excluded_by_reason[o == BoxOutcome::kExcludedSigma ? 0
                                    : o == BoxOutcome::kExcludedBall ? 1 : 2];
        excluded_volume += volume(w.depth);
      } else if (r.split < 0) {
        node.kind = kUndecidedLeaf;
        node.detail = static_cast<std::uint8_t>(o);
        noteUndecided(w, outcomeName(o),
                      o == BoxOutcome::kUndecidedBound ? 0 : o == BoxOutcome::kUndecidedDamping ? 1 : 2);
      } else {
        const std::size_t d = static_cast<std::size_t>(r.split);
        node.kind = kSplit;
        node.detail = static_cast<std::uint8_t>(r.split);
        const std::int32_t first = static_cast<std::int32_t>(nodes.size());
        nodes[static_cast<std::size_t>(w.node)].first_child = first;
        Work left = w, right = w;
        const double m = splitPoint(w.box.lo[d], w.box.hi[d]);
        left.box.hi[d] = m;
        right.box.lo[d] = m;
        left.node = first;
        right.node = first + 1;
        left.depth = right.depth = w.depth + 1;
        nodes.emplace_back();
        nodes.emplace_back();
        stack.push_back(right);
        stack.push_back(left);
      }
    }
  }
  // The budget ran out: what is left is undecided.
  if (!report.counterexample) {
    // From the top of the stack: the boxes the search was working on.
    for (auto it = stack.rbegin(); it != stack.rend(); ++it) {
      const Work& w = *it;
      nodes[static_cast<std::size_t>(w.node)].kind = kUndecidedLeaf;
      noteUndecided(w, "budget", 3);
    }
  }

  if (report.counterexample) {
    report.verdict = Verdict::kRefuted;
  } else if (report.undecided == 0) {
    if (report.proved == 0)
      throw ParamError("exclude_clamped",
                       "a region in which some state's step stays within the joint limits",
                       "every box of states clamps a joint at dt = " +
                           formatNumber(controller.dt_s) + " s");
    report.verdict = Verdict::kCertified;
  } else {
    report.verdict = Verdict::kUnknown;
  }
  const double region_volume = 1.0 - excluded_volume;
  report.proved_volume_fraction = region_volume > 0.0 ? proved_volume / region_volume : 0.0;

  if (search.keep_certificate && report.verdict == Verdict::kCertified) {
    std::string text = certificateHeader(leg, controller, region, report.proved + report.excluded,
                                         report.worst_proved_bound);
    std::vector<std::int32_t> order;
    for (int f = 5; f >= 0; --f) order.push_back(f);
    char line[64];
    while (!order.empty()) {
      const Node& node = nodes[static_cast<std::size_t>(order.back())];
      order.pop_back();
      if (node.kind == kSplit) {
        std::snprintf(line, sizeof line, "s %d\n", node.detail);
        order.push_back(node.first_child + 1);
        order.push_back(node.first_child);
      } else if (node.kind == kProvedLeaf) {
        std::snprintf(line, sizeof line, "p %.17g\n", node.bound);
      } else {
        std::snprintf(line, sizeof line, "x %s\n",
                      outcomeName(static_cast<BoxOutcome>(node.detail)));
      }
      text += line;
    }
    report.certificate = std::move(text);
  }
  report.time_s = elapsed();
  return report;
}

CertifiedMaxDt findMaxCertifiedDt(const LegParams& leg, const ControllerParams& controller,
                                  const CertifyRegion& region, const CertifySearch& search,
                                  const LyapunovSearch& falsifier) {
  CertifiedMaxDt result;
  ControllerParams at = controller;
  CertifySearch quiet = search;
  quiet.keep_certificate = false;
  const auto certifiedAt = [&](double dt) {
    at.dt_s = dt;
    ++result.runs;
    return certifyLyapunov(leg, at, region, quiet).verdict == Verdict::kCertified;
  };
  double good = 0.0, bad = 0.0;
  if (certifiedAt(controller.dt_s)) {
    good = controller.dt_s;
    for (int k = 0; k < CertifiedMaxDt::kMaxSteps && bad == 0.0; ++k) {
      if (certifiedAt(2.0 * good)) good *= 2.0;
      else bad = 2.0 * good;
    }
  } else {
    bad = controller.dt_s;
    for (int k = 0; k < CertifiedMaxDt::kMaxSteps && good == 0.0; ++k) {
      if (certifiedAt(0.5 * bad)) good = 0.5 * bad;
      else bad *= 0.5;
    }
  }
  if (good > 0.0 && bad > 0.0) {
    while (bad / good - 1.0 > CertifiedMaxDt::kRelativePrecision) {
      const double mid = 0.5 * (good + bad);
      (certifiedAt(mid) ? good : bad) = mid;
    }
    result.note = "certified at " + formatNumber(good) + " s, not at " + formatNumber(bad) + " s";
  } else if (good > 0.0) {
    result.note = "certified at every dt tried, up to " + formatNumber(good) + " s";
  } else {
    result.note = "not certified at any dt tried, down to " + formatNumber(bad) + " s";
  }
  if (good > 0.0) result.certified_max_dt_s = good;

  LyapunovRegion falsified_region;
  falsified_region.radius_m = region.radius_m;
  falsified_region.sigma_min_m = region.sigma_min_m;
  falsified_region.exclude_clamped = region.exclude_clamped;
  const MaxDtResult f = findMaxDt(leg, controller, falsified_region, falsifier);
  result.falsified_max_dt_s = f.max_dt_s;
  return result;
}

}  // namespace quadtrack::verify
