#include "quadtrack/verify/certify.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <functional>
#include <memory>
#include <limits>
#include <optional>
#include <stdexcept>
#include <nlohmann/json.hpp>
#include <thread>
#include <type_traits>
#include <unordered_map>

#include "quadtrack/common/parallel.hpp"
#include "quadtrack/common/param_error.hpp"
#include "quadtrack/mpi/mpi.hpp"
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
  std::uint8_t detail = 0;  // split dimension, the BoxOutcome of an excluded or undecided
                            // leaf, the ProofForm of a proved one
  double bound = 0.0;       // proved leaves: bound on V_after / V_before
};

// The order in which a box's coordinates are tried for its bisection, best
// first (the parent's trial scores), and the box's enclosure when its parent's
// trial already computed it.
// Every coordinate once: a fixed target's u (and the first joint held by the
// rotation symmetry) has width 0 and is never tried.
using SplitOrder = std::array<std::int8_t, kBoxDims>;
constexpr SplitOrder kNaturalOrder = {0, 1, 2, 3, 4, 5, 6, 7, 8};
static_assert(kBoxDims == 9, "kNaturalOrder names every box coordinate");

struct Work {
  std::int32_t node;
  int depth;
  StateBox box;
  SplitOrder order = kNaturalOrder;
  std::optional<BoxEnclosure> known;
};

int threadCount(int jobs) {
  return jobs > 0 ? jobs : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
}

// How well a bisection went: the worse half's relative decrease beyond the
// margin (+inf for a half proved or outside the region).
double childScore(const BoxEnclosure& e) {
  if (e.outcome == BoxOutcome::kProved || isExcluded(e.outcome))
    return std::numeric_limits<double>::infinity();
  if (e.outcome != BoxOutcome::kUndecidedBound) return -std::numeric_limits<double>::infinity();
  return std::isnan(e.decrease.lo) ? -std::numeric_limits<double>::infinity() : e.decrease.lo;
}

// Trial bisections (docs/verification.md, "Branch and bound"): every
// coordinate at the depths that are multiples of kFullTrialEvery, else only the
// kTried best of the parent's trial. The tree stays a function of the boxes and
// their ancestry, not of the order in which they are enclosed.
constexpr int kFullTrialEvery = 4;
constexpr int kTried = 3;

struct SplitChoice {
  int dim = -1;  // -1: too narrow everywhere
  SplitOrder order = kNaturalOrder;      // for the halves: tried coordinates by score, then the others
  std::optional<BoxEnclosure> left, right;  // the halves' enclosures, when a trial computed them
};

// With a moving target the annulus' inner edge cuts rho to [error_min / max |c|,
// ...]: where the lower rho half lies wholly inside the inner ball, a bisection
// of rho leaves the upper half's region part as the box's, so the trials score
// it no better than the box and never choose it, and rho stays as wide as
// [error_min / max |c|, 2 error_min / max |c|) at every depth (nu = v / rho
// with it). Such a bisection is taken without trials: the next one of rho then
// narrows it.
bool innerHalfOutside(const StepModel& model, const StateBox& box) {
  if (!(model.error_min_m > 0.0)) return false;
  const double lo = box.lo[kRhoDim], hi = box.hi[kRhoDim];
  if (!((hi - lo) / model.radius_m >= kMinWidth)) return false;
  double c2_max = 1.0;
  for (const std::size_t d : {std::size_t{3}, std::size_t{4}})
    c2_max += std::max(box.lo[d] * box.lo[d], box.hi[d] * box.hi[d]);
  return splitPoint(lo, hi) * std::sqrt(c2_max) < model.error_min_m;
}

// The same for the region's sigma bound (regionBox): where it cut off a
// half of the box's q2 or q3 range or more, that half holds no state of the
// region and a bisection there leaves the other half's region part as the box's.
// Moving targets only: fixed-target trees are kept as they are.
std::optional<int> halfCutOff(const StepModel& model, const StateBox& box, const BoxEnclosure& e) {
  if (!(model.target_speed_m_s > 0.0)) return std::nullopt;
  for (const int d : {1, 2}) {
    const std::size_t k = static_cast<std::size_t>(d);
    if (!(box.hi[k] - box.lo[k] >= kMinWidth)) continue;
    const double mid = splitPoint(box.lo[k], box.hi[k]);
    if (e.region_box.lo[k] >= mid || e.region_box.hi[k] <= mid) return d;
  }
  return std::nullopt;
}

// The coordinate to bisect: the one whose halves' enclosures are best (the
// box whose bisection contributes most to the bound), among those not yet
// narrower than kMinWidth (q in rad, the face coordinates as they are, rho
// relative to the radius). Ties go to the widest.
SplitChoice splitDimension(const StepModel& model, const Work& w, const BoxEnclosure& enclosure) {
  const StateBox& box = w.box;
  SplitChoice choice;
  choice.order = w.order;
  const double w1 = box.hi[1] - box.lo[1], w2 = box.hi[2] - box.lo[2];
  if (enclosure.outcome == BoxOutcome::kUndecidedDamping &&
      (enclosure.damping_at_q ||
       (enclosure.sigma_lo < model.sigma_min_m && std::max(w1, w2) > enclosure.growth_23))) {
    // Damping at q, or a box across the region's sigma boundary wider than
    // the step: cut it in q. sigma_min(J) depends on q2 and q3 only.
    if (std::max(w1, w2) >= kMinWidth) {
      choice.dim = w1 >= w2 ? 1 : 2;
      return choice;
    }
  }
  if (innerHalfOutside(model, box)) {
    choice.dim = kRhoDim;
    return choice;
  }
  if (const std::optional<int> d = halfCutOff(model, box, enclosure)) {
    choice.dim = *d;
    return choice;
  }
  const int tried = w.depth % kFullTrialEvery == 0 ? kBoxDims : kTried;
  std::array<double, kBoxDims> score;
  score.fill(-std::numeric_limits<double>::infinity());
  double best_score = -std::numeric_limits<double>::infinity(), best_width = 0.0;
  int considered = 0;
  for (int i = 0; i < kBoxDims && considered < tried; ++i) {
    const int d = w.order[static_cast<std::size_t>(i)];
    const std::size_t k = static_cast<std::size_t>(d);
    const double width = (box.hi[k] - box.lo[k]) / (d == 5 ? model.radius_m : 1.0);
    if (width < kMinWidth) continue;
    ++considered;
    StateBox left = box, right = box;
    left.hi[k] = right.lo[k] = splitPoint(box.lo[k], box.hi[k]);
    BoxEnclosure el = encloseStep(model, left), er = encloseStep(model, right);
    if (model.affine_form && enclosure.affine_in_trials) {
      refineWithAffine(model, &el, AffineScope::kTrial);
      refineWithAffine(model, &er, AffineScope::kTrial);
    }
    score[k] = std::min(childScore(el), childScore(er));
    if (choice.dim < 0 || score[k] > best_score || (score[k] == best_score && width > best_width)) {
      choice.dim = d;
      best_score = score[k];
      best_width = width;
      choice.left = el;
      choice.right = er;
    }
  }
  // The halves try first what scored best here (stable: ties keep the order).
  std::stable_sort(choice.order.begin(), choice.order.end(), [&](std::int8_t a, std::int8_t b) {
    return score[static_cast<std::size_t>(a)] > score[static_cast<std::size_t>(b)];
  });
  return choice;
}

struct Evaluated {
  BoxEnclosure enclosure;
  int split = -1;
  SplitChoice choice;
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
  const double rho = point.lo[kRhoDim];
  if (!(rho > 0.0)) return std::nullopt;
  const std::array<Interval, 3> c = faceVector(point);
  const Eigen::Vector3d q(point.lo[0], point.lo[1], point.lo[2]);
  const Eigen::Vector3d e = rho * Eigen::Vector3d(c[0].lo, c[1].lo, c[2].lo);
  if (e.norm() > model.radius_m || e.norm() < model.error_min_m) return std::nullopt;
  const std::array<Interval, 3> u = velocityVector(point);
  const Eigen::Vector3d u_point(u[0].lo, u[1].lo, u[2].lo);
  if (u_point.norm() > 1.0) return std::nullopt;
  if (legKinematics(model.leg, q).sigmaMin() < model.sigma_min_m) return std::nullopt;
  const LyapunovState s = evaluateState(model.leg, model.controller, q, footPosition(model.leg, q) + e,
                                        model.target_speed_m_s * u_point);
  if (model.exclude_clamped && s.clamped) return std::nullopt;
  if (!(s.ratio > 1.0 - model.margin)) return std::nullopt;
  Counterexample ce;
  ce.state = s;
  ce.state.found_by = FoundBy::kCertify;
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

// u spans the cube around the unit ball for a moving target, else [0, 0]:
// never split, so a fixed target's tree is the one without these coordinates.
// With the rotation symmetry the first joint is held at rotationReading (a
// zero width: never split).
// With the mirror symmetry the roots are kMirrorRoots: theta3 >= 0, e_y >= 0.
std::array<StateBox, 6> rootBoxes(const LegParams& leg, double radius, bool moving, bool symmetric,
                                  bool mirrored) {
  std::array<StateBox, 6> roots;
  for (int f = 0; f < 6; ++f) {
    StateBox& b = roots[static_cast<std::size_t>(f)];
    b.face = f;
    for (int i = 0; i < 3; ++i) {
      b.lo[static_cast<std::size_t>(i)] = leg.q_min_rad(i);
      b.hi[static_cast<std::size_t>(i)] = leg.q_max_rad(i);
    }
    if (symmetric) b.lo[0] = b.hi[0] = rotationReading(leg);
    b.lo[3] = b.lo[4] = -1.0;
    b.hi[3] = b.hi[4] = 1.0;
    if (mirrored) {
      const MirrorRoot& m = kMirrorRoots[static_cast<std::size_t>(f)];
      b.face = m.face;
      b.lo[static_cast<std::size_t>(m.coordinate)] = m.lo;
      b.hi[static_cast<std::size_t>(m.coordinate)] = m.hi;
      b.lo[2] = 0.0;
    }
    b.lo[kRhoDim] = 0.0;
    b.hi[kRhoDim] = radius;
    for (int i = 0; i < 3; ++i) {
      b.lo[static_cast<std::size_t>(kVelocityDim + i)] = moving ? -1.0 : 0.0;
      b.hi[static_cast<std::size_t>(kVelocityDim + i)] = moving ? 1.0 : 0.0;
    }
  }
  return roots;
}

// The rotation about the first joint's axis (the hip's z axis) maps the
// step of (q, e) to that of (q + alpha e_1, Rz(alpha) e) (docs/verification.md,
// "Rotational symmetry") when K commutes with Rz, i.e. K_xx = K_yy and its
// entries coupling x or y to another axis are 0, and the first joint's limits
// do not enter the claim: with exclude_clamped the claim is about unclamped
// steps only. Throws when either fails.
void requireRotationSymmetric(const ControllerParams& controller, const CertifyRegion& region) {
  const Eigen::Matrix3d& K = controller.K;
  const bool commutes = K(0, 0) == K(1, 1) && K(0, 1) == 0.0 && K(1, 0) == 0.0 && K(0, 2) == 0.0 &&
                        K(2, 0) == 0.0 && K(1, 2) == 0.0 && K(2, 1) == 0.0;
  if (!commutes)
    throw ParamError(fields::keyOf(&CertifySearch::rotation_symmetry),
                     "a gain K that commutes with the rotation about the first joint's axis "
                     "(K_xx = K_yy, no coupling of x or y to another axis)",
                     "K = [" + formatNumber(K(0, 0)) + ", " + formatNumber(K(0, 1)) + ", " +
                         formatNumber(K(0, 2)) + "; " + formatNumber(K(1, 0)) + ", " +
                         formatNumber(K(1, 1)) + ", " + formatNumber(K(1, 2)) + "; " +
                         formatNumber(K(2, 0)) + ", " + formatNumber(K(2, 1)) + ", " +
                         formatNumber(K(2, 2)) + "]");
  if (!region.exclude_clamped)
    throw ParamError(fields::keyOf(&CertifySearch::rotation_symmetry),
                     std::string(fields::keyOf(&CertifyRegion::exclude_clamped)) +
                         " (a clamp of the first joint does not commute with the rotation)",
                     "clamped states in the region");
}

// The two reflections (docs/verification.md, "Mirror symmetry") map the
// region and the step onto themselves when every joint's limits are symmetric
// about 0, no joint has an offset (theta = q) and K is diagonal (it commutes
// with diag(1, 1, -1) and diag(1, -1, 1)). Throws when one fails.
void requireMirrorSymmetric(const LegParams& leg, const ControllerParams& controller) {
  const auto key = fields::keyOf(&CertifySearch::mirror_symmetry);
  for (int i = 0; i < 3; ++i) {
    if (!(leg.q_min_rad(i) == -leg.q_max_rad(i)))
      throw ParamError(key, "joint limits symmetric about 0 (q_min = -q_max)",
                       "joint " + std::to_string(i + 1) + " in [" + formatNumber(leg.q_min_rad(i)) +
                           ", " + formatNumber(leg.q_max_rad(i)) + "]");
    if (leg.theta_offset_rad(i) != 0.0)
      throw ParamError(key, "no joint offsets (theta = q)",
                       "theta_offset " + formatNumber(leg.theta_offset_rad(i)) + " of joint " +
                           std::to_string(i + 1));
  }
  const Eigen::Matrix3d& K = controller.K;
  if (!(K(0, 1) == 0.0 && K(1, 0) == 0.0 && K(0, 2) == 0.0 && K(2, 0) == 0.0 && K(1, 2) == 0.0 &&
        K(2, 1) == 0.0))
    throw ParamError(key, "a diagonal gain K (it must commute with both reflections)",
                     "K with off-diagonal entries");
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
  throw ParamError(fields::keyOf(&CertifyRegion::sigma_min_m),
                   "a bound that some joint configuration within the limits reaches (sigma_min(J) "
                   "is at most " + formatNumber(upper) + " m/rad over the joint box, " +
                       formatNumber(found) + " m/rad found): the region is empty",
                   formatNumber(sigma_min));
}

// --- the search: a frontier, then its subtrees over the MPI ranks -----------
//
// Every box's outcome and bisection are functions of the box alone, so the
// tree of a finished search does not depend on the order in which its boxes
// are enclosed. certifyLyapunov first searches breadth first from the six
// roots, the same on every rank, until at least CertifySearch::frontier boxes
// are pending (or kFrontierBoxes are enclosed); it then deals those frontier
// boxes over the ranks round-robin, each rank searching its subtrees depth
// first on its threads, and gathers every subtree in frontier order. The box
// budget is handed out in rounds (gathered after each) that do not depend on
// the rank count either; only the deadline does. Between rounds the deal is
// rebalanced: while fewer than kMaxPieces pieces are unfinished, each
// unfinished piece hands off every pending box of its stack but the top one
// as a piece of its own, dealt to the rank with the fewest unfinished pieces.
// Which boxes are handed off depends only on the gathered stack sizes, so the
// pieces (and with them the budget's shares and the report) are the same for
// any rank count; only who searches a piece depends on it.

constexpr long kFrontierBoxes = 2048;          // boxes enclosed breadth first at most
constexpr long kRoundBoxes = 32;               // a piece's boxes in the first round
                                               // (doubling each round,
constexpr long kRoundBoxesMax = 1024;          // up to this: no piece outweighs a round)
constexpr long kMaxPieces = 8192;              // unfinished pieces beyond which none hands off
constexpr std::size_t kStepBoxes = 4 * kBatch; // boxes of several subtrees enclosed together

UndecidedReason undecidedReason(BoxOutcome o) {
  return o == BoxOutcome::kUndecidedBound     ? UndecidedReason::kBound
         : o == BoxOutcome::kUndecidedDamping ? UndecidedReason::kDamping
                                              : UndecidedReason::kSpeedLimit;
}

ExcludedReason excludedReason(BoxOutcome o) {
  return o == BoxOutcome::kExcludedSigma  ? ExcludedReason::kSigma
         : o == BoxOutcome::kExcludedBall ? ExcludedReason::kBall
                                          : ExcludedReason::kClamped;
}

// What a part of the tree contributes to the report; the parts add up in
// frontier order.
struct Tally {
  long total = 0, proved = 0, excluded = 0, undecided = 0;
  fields::EnumCounts<ExcludedReason> excluded_by_reason;
  fields::EnumCounts<UndecidedReason> undecided_by_reason;
  double worst_proved_bound = 0.0;
  // Leaves per depth: a box at depth d is 2^-d / 6 of the region's boxes, so
  // the volumes are a function of the tree, whatever the order of the search.
  std::vector<long> proved_at_depth, excluded_at_depth;
  std::vector<std::pair<StateBox, UndecidedReason>> listed;  // the first kMaxListed undecided
  std::optional<StateBox> counterexample_box;    // the first box whose centre violates the claim

  void add(const Tally& t) {
    total += t.total;
    proved += t.proved;
    excluded += t.excluded;
    undecided += t.undecided;
    excluded_by_reason += t.excluded_by_reason;
    undecided_by_reason += t.undecided_by_reason;
    worst_proved_bound = std::max(worst_proved_bound, t.worst_proved_bound);
    addAtDepth(&proved_at_depth, t.proved_at_depth);
    addAtDepth(&excluded_at_depth, t.excluded_at_depth);
    for (const auto& b : t.listed)
      if (listed.size() < CertifyReport::kMaxListed) listed.push_back(b);
    if (!counterexample_box) counterexample_box = t.counterexample_box;
  }
  void noteUndecided(const Work& w, UndecidedReason reason) {
    ++undecided;
    ++undecided_by_reason[reason];
    if (listed.size() < CertifyReport::kMaxListed) listed.emplace_back(w.box, reason);
  }
  static void countAt(std::vector<long>* at, int depth) {
    if (at->size() <= static_cast<std::size_t>(depth)) at->resize(static_cast<std::size_t>(depth) + 1);
    ++(*at)[static_cast<std::size_t>(depth)];
  }
  static void addAtDepth(std::vector<long>* at, const std::vector<long>& more) {
    if (at->size() < more.size()) at->resize(more.size());
    for (std::size_t d = 0; d < more.size(); ++d) (*at)[d] += more[d];
  }
};

// The volume of leaves counted per depth, as a fraction of the whole box
// space, summed from the deepest (smallest) up.
double volumeOf(const std::vector<long>& at_depth) {
  double v = 0.0;
  for (std::size_t d = at_depth.size(); d-- > 0;)
    v += static_cast<double>(at_depth[d]) * std::ldexp(1.0 / 6.0, -static_cast<int>(d));
  return v;
}

// Encloses the boxes in parallel (kChunk boxes an index): each result is a
// function of its box alone.
void evaluate(const StepModel& model, int threads, const std::vector<Work>& boxes,
              std::vector<Evaluated>* results) {
  const std::size_t n = boxes.size();
  results->assign(n, Evaluated{});
  const int chunks = static_cast<int>((n + kChunk - 1) / kChunk);
  parallelFor(chunks, threads, [&](int chunk) {
    const std::size_t end = std::min(n, static_cast<std::size_t>(chunk + 1) * kChunk);
    for (std::size_t i = static_cast<std::size_t>(chunk) * kChunk; i < end; ++i) {
      Evaluated& r = (*results)[i];
      r.enclosure = boxes[i].known ? *boxes[i].known : encloseStep(model, boxes[i].box);
      if (model.affine_form) refineWithAffine(model, &r.enclosure);
      if (!isUndecided(r.enclosure.outcome)) continue;
      r.choice = splitDimension(model, boxes[i], r.enclosure);
      r.split = r.choice.dim;
      r.counterexample = probeCentre(model, boxes[i].box);
    }
  });
}

// Records box w's outcome in its node and the tally; a bisected box gets two
// new nodes and returns its halves (lower first).
std::optional<std::pair<Work, Work>> settle(const Work& w, const Evaluated& r,
                                            std::vector<Node>* nodes, Tally* tally) {
  if (r.counterexample && !tally->counterexample_box) tally->counterexample_box = w.box;
  Node& node = (*nodes)[static_cast<std::size_t>(w.node)];
  const BoxOutcome o = r.enclosure.outcome;
  if (o == BoxOutcome::kProved) {
    node.kind = kProvedLeaf;
    node.detail = static_cast<std::uint8_t>(r.enclosure.proved_by);
    node.bound = r.enclosure.ratio_bound;
    ++tally->proved;
    Tally::countAt(&tally->proved_at_depth, w.depth);
    tally->worst_proved_bound = std::max(tally->worst_proved_bound, node.bound);
    return std::nullopt;
  }
  if (isExcluded(o)) {
    node.kind = kExcludedLeaf;
    node.detail = static_cast<std::uint8_t>(o);
    ++tally->excluded;
    ++tally->excluded_by_reason[excludedReason(o)];
    Tally::countAt(&tally->excluded_at_depth, w.depth);
    return std::nullopt;
  }
  if (r.split < 0) {
    node.kind = kUndecidedLeaf;
    node.detail = static_cast<std::uint8_t>(o);
    tally->noteUndecided(w, undecidedReason(o));
    return std::nullopt;
  }
  const std::size_t d = static_cast<std::size_t>(r.split);
  node.kind = kSplit;
  node.detail = static_cast<std::uint8_t>(r.split);
  const std::int32_t first = static_cast<std::int32_t>(nodes->size());
  node.first_child = first;
  Work left = w, right = w;
  const double m = splitPoint(w.box.lo[d], w.box.hi[d]);
  left.box.hi[d] = m;
  right.box.lo[d] = m;
  left.node = first;
  right.node = first + 1;
  left.depth = right.depth = w.depth + 1;
  left.order = right.order = r.choice.order;
  left.known = r.choice.left;
  right.known = r.choice.right;
  nodes->emplace_back();
  nodes->emplace_back();
  return std::make_pair(left, right);
}

// The tree above the frontier, searched breadth first from the roots.
struct Frontier {
  std::vector<Node> nodes;    // roots 0..5
  std::vector<Work> pending;  // the frontier: boxes not enclosed yet, in order
  Tally tally;
};

Frontier searchFrontier(const StepModel& model, const std::array<StateBox, 6>& roots, int threads,
                        std::size_t frontier, long max_boxes) {
  Frontier f;
  f.nodes.resize(6);
  for (int k = 0; k < 6; ++k) f.pending.push_back(Work{k, 0, roots[static_cast<std::size_t>(k)], kNaturalOrder, std::nullopt});
  std::vector<Evaluated> results;
  std::vector<Work> level, next;
  while (!f.pending.empty() && f.pending.size() < frontier && f.tally.total < kFrontierBoxes &&
         f.tally.total < max_boxes && !f.tally.counterexample_box) {
    const std::size_t n =
        std::min(f.pending.size(), static_cast<std::size_t>(max_boxes - f.tally.total));
    level.assign(f.pending.begin(), f.pending.begin() + static_cast<std::ptrdiff_t>(n));
    next.assign(f.pending.begin() + static_cast<std::ptrdiff_t>(n), f.pending.end());
    evaluate(model, threads, level, &results);
    f.tally.total += static_cast<long>(n);
    for (std::size_t i = 0; i < n; ++i) {
      if (const auto halves = settle(level[i], results[i], &f.nodes, &f.tally)) {
        next.push_back(halves->first);
        next.push_back(halves->second);
      }
    }
    f.pending.swap(next);
  }
  return f;
}

// A piece: one frontier box's subtree, or a box handed off by another piece,
// searched depth first.
struct Subtree {
  std::vector<Node> nodes;  // nodes[0]: the piece's box
  std::vector<Work> stack;  // top: the box enclosed next
  Tally tally;
  // Pending nodes handed off (rebalance): node -> the piece that searches it.
  std::unordered_map<std::int32_t, int> handed_off;

  explicit Subtree(const Work& root) : nodes(1) {
    Work w = root;
    w.node = 0;
    stack.push_back(w);
  }
  bool finished() const { return stack.empty() || tally.counterexample_box.has_value(); }
};

// Searches subtree i for at most allowance[i] more boxes, or until it is
// finished: batches of up to kBatch boxes from the top of its stack, merged
// in order with the children pushed so the lower half is taken next; the
// batches of several subtrees are enclosed together. The boxes each subtree
// encloses are those it would enclose searched alone. False: the deadline
// passed first.
bool searchSubtrees(const StepModel& model, int threads, const std::vector<Subtree*>& trees,
                    std::vector<long> allowance, const std::function<bool()>& time_up) {
  std::vector<Work> boxes;
  std::vector<std::pair<std::size_t, std::size_t>> spans;  // (subtree, boxes)
  std::vector<Evaluated> results;
  for (;;) {
    boxes.clear();
    spans.clear();
    for (std::size_t t = 0; t < trees.size() && boxes.size() < kStepBoxes; ++t) {
      Subtree& s = *trees[t];
      if (allowance[t] <= 0 || s.finished()) continue;
      const std::size_t n = std::min<std::size_t>(
          {s.stack.size(), static_cast<std::size_t>(kBatch), static_cast<std::size_t>(allowance[t])});
      boxes.insert(boxes.end(), s.stack.end() - static_cast<std::ptrdiff_t>(n), s.stack.end());
      s.stack.resize(s.stack.size() - n);
      allowance[t] -= static_cast<long>(n);
      spans.emplace_back(t, n);
    }
    if (spans.empty()) return true;
    if (time_up()) {  // put the boxes back: they stay undecided
      std::size_t at = 0;
      for (const auto& [t, n] : spans) {
        Subtree& s = *trees[t];
        s.stack.insert(s.stack.end(), boxes.begin() + static_cast<std::ptrdiff_t>(at),
                       boxes.begin() + static_cast<std::ptrdiff_t>(at + n));
        at += n;
      }
      return false;
    }
    evaluate(model, threads, boxes, &results);
    std::size_t at = 0;
    for (const auto& [t, n] : spans) {
      Subtree& s = *trees[t];
      s.tally.total += static_cast<long>(n);
      for (std::size_t i = at; i < at + n; ++i) {
        if (const auto halves = settle(boxes[i], results[i], &s.nodes, &s.tally)) {
          s.stack.push_back(halves->second);
          s.stack.push_back(halves->first);
        }
      }
      at += n;
    }
  }
}

// A subtree for mpi::allGather, bit for bit (doubles carry the counts, exact
// below 2^53): the tally, then with `with_tree` its nodes in preorder, each
// kind * 256 + detail, a proved leaf followed by its bound, a handed-off box
// (kPending) by the piece that searched it.
void putBox(std::vector<double>* v, const StateBox& b) {
  v->insert(v->end(), b.lo.begin(), b.lo.end());
  v->insert(v->end(), b.hi.begin(), b.hi.end());
  v->push_back(b.face);
}

// A pending box with its split order and, when its parent's trial computed
// it, its enclosure as the trial left it (its bytes: the same binary on every
// rank), so that the box is searched as it would have been where it was.
static_assert(std::is_trivially_copyable_v<BoxEnclosure>, "BoxEnclosure travels as its bytes");
constexpr std::size_t kEnclosureDoubles = (sizeof(BoxEnclosure) + sizeof(double) - 1) / sizeof(double);

void putWork(std::vector<double>* v, const Work& w) {
  putBox(v, w.box);
  v->push_back(w.depth);
  v->insert(v->end(), w.order.begin(), w.order.end());
  v->push_back(w.known ? 1.0 : 0.0);
  if (!w.known) return;
  std::array<double, kEnclosureDoubles> bytes{};
  std::memcpy(bytes.data(), &*w.known, sizeof(BoxEnclosure));
  v->insert(v->end(), bytes.begin(), bytes.end());
}

// Reads back what putBox, putWork and packSubtree wrote.
struct Unpacker {
  const std::vector<double>& v;
  std::size_t at = 0;

  double next() {
    if (at >= v.size()) throw std::logic_error("certifyLyapunov: a gathered piece is cut short");
    return v[at++];
  }
  long count() { return static_cast<long>(next()); }
  StateBox box() {
    StateBox b;
    for (double& x : b.lo) x = next();
    for (double& x : b.hi) x = next();
    b.face = static_cast<int>(next());
    return b;
  }
  Work work() {
    Work w{0, 0, box(), kNaturalOrder, std::nullopt};
    w.depth = static_cast<int>(next());
    for (std::int8_t& d : w.order) d = static_cast<std::int8_t>(next());
    if (next() == 0.0) return w;
    if (at + kEnclosureDoubles > v.size()) throw std::logic_error("certifyLyapunov: a gathered box is cut short");
    BoxEnclosure e;
    std::memcpy(static_cast<void*>(&e), v.data() + at, sizeof(BoxEnclosure));
    at += kEnclosureDoubles;
    w.known = e;
    return w;
  }
};

std::vector<double> packSubtree(const Subtree& s, bool with_tree) {
  const Tally& t = s.tally;
  std::vector<double> v = {static_cast<double>(t.total), static_cast<double>(t.proved),
                           static_cast<double>(t.excluded), static_cast<double>(t.undecided)};
  for (long n : t.excluded_by_reason.counts) v.push_back(static_cast<double>(n));
  for (long n : t.undecided_by_reason.counts) v.push_back(static_cast<double>(n));
  v.push_back(t.worst_proved_bound);
  v.push_back(t.counterexample_box ? 1.0 : 0.0);
  if (t.counterexample_box) putBox(&v, *t.counterexample_box);
  v.push_back(static_cast<double>(t.listed.size()));
  for (const auto& [box, reason] : t.listed) {
    putBox(&v, box);
    v.push_back(static_cast<double>(fields::EnumCounts<UndecidedReason>::index(reason)));
  }
  for (const std::vector<long>* at : {&t.proved_at_depth, &t.excluded_at_depth}) {
    v.push_back(static_cast<double>(at->size()));
    for (long n : *at) v.push_back(static_cast<double>(n));
  }
  v.push_back(with_tree ? 1.0 : 0.0);
  if (!with_tree) return v;
  std::vector<std::int32_t> order = {0};
  while (!order.empty()) {
    const std::int32_t id = order.back();
    const Node& node = s.nodes[static_cast<std::size_t>(id)];
    order.pop_back();
    v.push_back(node.kind * 256.0 + node.detail);
    if (node.kind == kProvedLeaf) v.push_back(node.bound);
    if (node.kind == kPending) {
      const auto piece = s.handed_off.find(id);
      if (piece == s.handed_off.end())
        throw std::logic_error("certifyLyapunov: a finished piece has a pending box");
      v.push_back(piece->second);
    }
    if (node.kind == kSplit) {
      order.push_back(node.first_child + 1);
      order.push_back(node.first_child);
    }
  }
  return v;
}

struct PackedSubtree {
  Tally tally;
  std::vector<double> tree;  // the preorder codes (packSubtree), empty without
};

PackedSubtree unpackSubtree(const std::vector<double>& v) {
  Unpacker in{v};
  PackedSubtree p;
  Tally& t = p.tally;
  t.total = in.count();
  t.proved = in.count();
  t.excluded = in.count();
  t.undecided = in.count();
  for (long& n : t.excluded_by_reason.counts) n = in.count();
  for (long& n : t.undecided_by_reason.counts) n = in.count();
  t.worst_proved_bound = in.next();
  if (in.next() != 0.0) t.counterexample_box = in.box();
  for (long n = in.count(); n > 0; --n) {
    const StateBox b = in.box();
    t.listed.emplace_back(b, kUndecidedReasonNames.at(static_cast<std::size_t>(in.next())).value);
  }
  for (std::vector<long>* depth : {&t.proved_at_depth, &t.excluded_at_depth}) {
    depth->resize(static_cast<std::size_t>(in.count()));
    for (long& n : *depth) n = in.count();
  }
  if (in.next() != 0.0) p.tree.assign(v.begin() + static_cast<std::ptrdiff_t>(in.at), v.end());
  return p;
}

// The certificate's lines of a node code (packSubtree's kind * 256 + detail).
void appendNodeLine(std::string* text, int kind, int detail, double bound) {
  char line[64];
  if (kind == kSplit)
    std::snprintf(line, sizeof line, "s %d\n", detail);
  else if (kind == kProvedLeaf)
    std::snprintf(line, sizeof line, "p %.17g %c\n", bound, proofFormLetter(static_cast<ProofForm>(detail)));
  else
    std::snprintf(line, sizeof line, "x %s\n", outcomeName(static_cast<BoxOutcome>(detail)));
  *text += line;
}

// A piece's lines, each handed-off box replaced by its piece's.
void appendPiece(std::string* text, const std::vector<PackedSubtree>& pieces, int root) {
  std::vector<std::pair<std::size_t, std::size_t>> open = {{static_cast<std::size_t>(root), 0}};
  while (!open.empty()) {
    const std::size_t piece = open.back().first;
    std::size_t& i = open.back().second;
    const std::vector<double>& codes = pieces[piece].tree;
    if (i >= codes.size()) {
      open.pop_back();
      continue;
    }
    const int code = static_cast<int>(codes[i++]);
    const int kind = code / 256;
    if (kind != kPending) {
      appendNodeLine(text, kind, code % 256, kind == kProvedLeaf ? codes[i++] : 0.0);
      continue;
    }
    // A piece hands off only to pieces made after it.
    if (i >= codes.size() || !(codes[i] > static_cast<double>(piece) &&
                               codes[i] < static_cast<double>(pieces.size())))
      throw std::logic_error("certifyLyapunov: a handed-off box names no later piece");
    const std::size_t next = static_cast<std::size_t>(codes[i++]);
    open.emplace_back(next, 0);
  }
}

// The certificate's tree: the frontier's nodes in preorder, each frontier box
// replaced by its subtree's (already in preorder).
std::string certificateTree(const Frontier& f, const std::vector<PackedSubtree>& subtrees) {
  std::vector<int> subtree_at(f.nodes.size(), -1);
  for (std::size_t i = 0; i < f.pending.size(); ++i)
    subtree_at[static_cast<std::size_t>(f.pending[i].node)] = static_cast<int>(i);
  std::string text;
  std::vector<std::int32_t> order;
  for (int k = 5; k >= 0; --k) order.push_back(k);
  while (!order.empty()) {
    const std::int32_t n = order.back();
    order.pop_back();
    const int s = subtree_at[static_cast<std::size_t>(n)];
    if (s >= 0) {
      appendPiece(&text, subtrees, s);
      continue;
    }
    const Node& node = f.nodes[static_cast<std::size_t>(n)];
    appendNodeLine(&text, node.kind, node.detail, node.bound);
    if (node.kind == kSplit) {
      order.push_back(node.first_child + 1);
      order.push_back(node.first_child);
    }
  }
  return text;
}

// The pieces and who searches them: the same tables on every rank.
struct Deal {
  std::vector<int> owner;
  std::vector<char> finished;
  std::vector<long> undecided;
  std::vector<std::unique_ptr<Subtree>> mine;  // null: another rank's piece

  void add(int rank, const Work& root) {
    owner.push_back(rank);
    finished.push_back(0);
    undecided.push_back(0);
    mine.push_back(rank == mpi::rank() ? std::make_unique<Subtree>(root) : nullptr);
  }
};

// The rebalancing between rounds (above): `pending` holds each piece's stack
// size after the round, as gathered.
void rebalance(Deal* deal, const std::vector<long>& pending) {
  const std::size_t pieces = deal->owner.size();
  std::vector<long> unfinished_on(static_cast<std::size_t>(mpi::size()), 0);
  long unfinished = 0;
  for (std::size_t i = 0; i < pieces; ++i) {
    if (deal->finished[i]) continue;
    ++unfinished;
    ++unfinished_on[static_cast<std::size_t>(deal->owner[i])];
  }
  std::vector<int> owners;
  std::vector<std::vector<double>> handed;
  int next_piece = static_cast<int>(pieces);
  for (std::size_t i = 0; i < pieces && unfinished < kMaxPieces; ++i) {
    if (deal->finished[i] || pending[i] < 2) continue;
    owners.push_back(deal->owner[i]);
    handed.emplace_back();
    if (Subtree* s = deal->mine[i].get()) {
      if (s->stack.size() != static_cast<std::size_t>(pending[i]))
        throw std::logic_error("certifyLyapunov: a piece's stack is not the one gathered");
      const std::size_t keep = s->stack.size() - 1;  // the top box stays
      for (std::size_t k = 0; k < keep; ++k) {
        putWork(&handed.back(), s->stack[k]);
        s->handed_off.emplace(s->stack[k].node, next_piece + static_cast<int>(k));
      }
      s->stack.erase(s->stack.begin(), s->stack.begin() + static_cast<std::ptrdiff_t>(keep));
    }
    next_piece += static_cast<int>(pending[i] - 1);
    unfinished += pending[i] - 1;
  }
  for (const std::vector<double>& boxes : mpi::allGather(owners, handed)) {
    for (Unpacker in{boxes}; in.at < boxes.size();) {
      const Work root = in.work();
      const auto least = std::min_element(unfinished_on.begin(), unfinished_on.end());
      ++*least;
      deal->add(static_cast<int>(least - unfinished_on.begin()), root);
    }
  }
  if (deal->owner.size() != static_cast<std::size_t>(next_piece))
    throw std::logic_error("certifyLyapunov: the pieces handed off are not those gathered");
}

}  // namespace

const char* verdictName(Verdict verdict) { return fields::nameOf(verdict); }

namespace {

// sup |d^2 FK(q)[u, u]| over the joint box and |u| = 1. In the hip frame turned
// by theta1 (radial b2, tangential b1, z; FK = reach b2 + w b3, the frame of
// enclosure_detail::jacobianTimes) d^2 FK[u, u] = b2 u^T A_r u + b1 u^T A_t u +
// b3 u^T A_z u with
//   A_r = [[-reach, 0, 0], [0, -u, -L3 c23], [0, -L3 c23, -L3 c23]],
//   A_t = [[0, du2, du3], [du2, 0, 0], [du3, 0, 0]],
//   A_z = [[0, 0, 0], [0, L2 s2 + L3 s23, L3 s23], [0, L3 s23, L3 s23]],
// so its norm is at most sqrt(|A_r|^2 + |A_t|^2 + |A_z|^2) (spectral norms, in
// closed form: |A_t| = sqrt(du2^2 + du3^2), a 2x2 block [[p, r], [r, r]] has
// |p + r| / 2 + sqrt(((p - r) / 2)^2 + r^2)). They depend on theta2, theta3
// only; the maximum is enclosed over a grid of kCurvatureCells^2 boxes of q2, q3.
constexpr int kCurvatureCells = 128;

double curvatureBound(const LegParams& leg) {
  const double L2 = leg.a_m(1), L3 = leg.a_m(2);
  const auto block = [](Interval p, Interval r) {
    return abs(p + r) * 0.5 + sqrt(sqr((p - r) * 0.5) + sqr(r));
  };
  double bound = 0.0;
  const double w2 = (leg.q_max_rad(1) - leg.q_min_rad(1)) / kCurvatureCells;
  const double w3 = (leg.q_max_rad(2) - leg.q_min_rad(2)) / kCurvatureCells;
  for (int i = 0; i < kCurvatureCells; ++i) {
    for (int j = 0; j < kCurvatureCells; ++j) {
      // Each cell ends where the next begins (the same expression): no gaps.
      const auto edge = [&](int n, int d, double w) {
        return n == kCurvatureCells ? leg.q_max_rad(d) : leg.q_min_rad(d) + n * w;
      };
      const enclosure_detail::Kin k = enclosure_detail::kinematics(
          leg, {Interval(0.0), Interval(edge(i, 1, w2), edge(i + 1, 1, w2)),
                Interval(edge(j, 2, w3), edge(j + 1, 2, w3))});
      const Interval m = L3 * k.c23;
      const double r_norm = std::max(abs(k.reach).hi, block(k.dw2, -m).hi);  // -u = dw2
      const double t_norm = sqrt(sqr(k.du2) + sqr(k.du3)).hi;
      const double z_norm = block(L2 * k.s2 + L3 * k.s23, L3 * k.s23).hi;
      bound = std::max(bound, sqrt(sqr(Interval(r_norm)) + sqr(Interval(t_norm)) + sqr(Interval(z_norm))).hi);
    }
  }
  return bound;
}

}  // namespace

std::optional<double> errorMinBound(const LegParams& leg, const ControllerParams& controller,
                                    double sigma_min_m, double target_speed_m_s, double margin) {
  if (!(target_speed_m_s > 0.0)) return 0.0;
  if (!(sigma_min_m > 0.0)) return std::nullopt;
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(controller.K, Eigen::EigenvaluesOnly);
  const double l_min = eig.eigenvalues()(0), l_max = eig.eigenvalues()(2);
  const double h = controller.dt_s;
  // The step's linear part P(-h K): Euler 1 - x, RK4 the Taylor polynomial of e^-x to x^4.
  double linear = 0.0;
  for (int i = 0; i < 3; ++i) {
    const double x = h * eig.eigenvalues()(i);
    const double p = controller.integrator == Integrator::kEuler
                         ? 1.0 - x
                         : 1.0 - x + x * x / 2.0 - x * x * x / 6.0 + x * x * x * x / 24.0;
    linear = std::max(linear, std::abs(p));
  }
  const double b = std::sqrt(1.0 - margin) - linear;
  const double a = std::sqrt(l_max / l_min) * h * h * curvatureBound(leg) /
                   (2.0 * sigma_min_m * sigma_min_m);
  const double V = target_speed_m_s;
  // a (V + l_max r)^2 <= b r: roots of a l_max^2 r^2 + (2 a V l_max - b) r + a V^2;
  // the smaller as 2 C / (-B + sqrt(B^2 - 4 A C)) (no cancellation), B^2 - 4 A C = b (b - 4 a V l_max).
  const double disc = b * (b - 4.0 * a * V * l_max);
  if (!(b > 0.0) || !(disc >= 0.0)) return std::nullopt;
  return 2.0 * a * V * V / (b - 2.0 * a * V * l_max + std::sqrt(disc));
}

CertifyRegion resolveRegion(const LegParams& leg, const ControllerParams& controller,
                            const CertifyRegion& region) {
  CertifyRegion r = region;
  if (r.error_min_m) return r;
  const std::optional<double> bound = errorMinBound(leg, controller, region.sigma_min_m,
                                                    region.target_speed_m_s, region.margin);
  if (!bound)
    throw ParamError(fields::keyOf(&CertifyRegion::error_min_m),
                     "a stated error_min: with sigma_min = " + formatNumber(region.sigma_min_m) +
                         " m/rad, dt = " + formatNumber(controller.dt_s) + " s and margin " +
                         formatNumber(region.margin) +
                         " the step's second-order bound leaves no annulus for target_speed " +
                         formatNumber(region.target_speed_m_s) + " m/s (docs/verification.md)",
                     "none");
  r.error_min_m = *bound;
  return r;
}

void validate(const CertifySearch& search) { fields::validate(search, ""); }

CertifyReport certifyLyapunov(const LegParams& leg, const ControllerParams& controller,
                              const CertifyRegion& stated, const CertifySearch& search) {
  const auto start = std::chrono::steady_clock::now();
  validate(leg);
  {
    ControllerParams one_step = controller;
    one_step.duration_s = controller.dt_s;
    validate(one_step);
  }
  validate(stated);
  validate(search);
  requireSigmaReachable(leg, stated.sigma_min_m);
  const CertifyRegion region = resolveRegion(leg, controller, stated);
  StepModel model = makeStepModel(leg, controller, region.radius_m, region.sigma_min_m,
                                  region.margin, region.exclude_clamped, region.target_speed_m_s,
                                  *region.error_min_m);
  model.affine_form = search.affine_form;
  if (search.rotation_symmetry) requireRotationSymmetric(controller, region);
  model.rotation_symmetric = search.rotation_symmetry;
  if (search.mirror_symmetry) requireMirrorSymmetric(leg, controller);
  const int threads = threadCount(search.jobs);
  const auto elapsed = [&] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  };

  // The frontier, on every rank alike (not interrupted by the deadline: it
  // encloses at most kFrontierBoxes plus one level).
  Frontier frontier = searchFrontier(model, rootBoxes(leg, region.radius_m, region.target_speed_m_s > 0.0, search.rotation_symmetry,
                                               search.mirror_symmetry),
                                     threads,
                                     static_cast<std::size_t>(search.frontier), search.max_boxes);
  const bool refuted_above = frontier.tally.counterexample_box.has_value();
  const int n = refuted_above ? 0 : static_cast<int>(frontier.pending.size());

  // The pieces, each on its owner rank, in rounds: the boxes left are shared
  // among the unfinished pieces (kRoundBoxes << round each at most, up to
  // kRoundBoxesMax), and the round's outcome, gathered, decides the next and
  // the rebalancing on every rank alike.
  Deal deal;
  for (int i = 0; i < n; ++i) deal.add(i % mpi::size(), frontier.pending[static_cast<std::size_t>(i)]);
  long boxes_left = search.max_boxes - frontier.tally.total;
  bool refuted = refuted_above, out_of_time = false;
  for (int round = 0; !refuted && !out_of_time && boxes_left > 0; ++round) {
    std::vector<int> active;
    for (std::size_t i = 0; i < deal.owner.size(); ++i)
      if (!deal.finished[i]) active.push_back(static_cast<int>(i));
    if (active.empty()) break;
    const long cap = std::min(kRoundBoxes << std::min(round, 30), kRoundBoxesMax);
    const long share = boxes_left / static_cast<long>(active.size());
    const long extra = boxes_left % static_cast<long>(active.size());
    std::vector<Subtree*> trees;
    std::vector<long> allowance;
    std::vector<int> searched;
    for (std::size_t k = 0; k < active.size(); ++k) {
      Subtree* s = deal.mine[static_cast<std::size_t>(active[k])].get();
      if (!s) continue;
      trees.push_back(s);
      allowance.push_back(std::min(cap, share + (static_cast<long>(k) < extra ? 1 : 0)));
      searched.push_back(active[k]);
    }
    std::vector<long> before;
    for (const Subtree* s : trees) before.push_back(s->tally.total);
    const bool in_time = searchSubtrees(model, threads, trees, allowance,
                                        [&] { return elapsed() > search.time_limit_s; });
    // [boxes enclosed this round, finished, refuted, this rank out of time, undecided, pending]
    std::vector<std::vector<double>> outcome(deal.owner.size());
    for (std::size_t t = 0; t < trees.size(); ++t) {
      const Subtree& s = *trees[t];
      outcome[static_cast<std::size_t>(searched[t])] = {
          static_cast<double>(s.tally.total - before[t]), s.finished() ? 1.0 : 0.0,
          s.tally.counterexample_box ? 1.0 : 0.0, in_time ? 0.0 : 1.0,
          static_cast<double>(s.tally.undecided), static_cast<double>(s.stack.size())};
    }
    const std::vector<std::vector<double>> all = mpi::allGather(deal.owner, outcome);
    std::vector<long> pending(deal.owner.size(), 0);
    for (const int i : active) {
      const std::vector<double>& o = all[static_cast<std::size_t>(i)];
      boxes_left -= static_cast<long>(o[0]);
      deal.finished[static_cast<std::size_t>(i)] = o[1] != 0.0;
      refuted = refuted || o[2] != 0.0;
      out_of_time = out_of_time || o[3] != 0.0;
      deal.undecided[static_cast<std::size_t>(i)] = static_cast<long>(o[4]);
      pending[static_cast<std::size_t>(i)] = static_cast<long>(o[5]);
    }
    if (!refuted && !out_of_time && boxes_left > 0) rebalance(&deal, pending);
  }
  bool all_finished = true;
  long undecided_below = 0;
  for (std::size_t i = 0; i < deal.owner.size(); ++i) {
    all_finished = all_finished && deal.finished[i];
    undecided_below += deal.undecided[i];
  }
  const bool certified = !refuted && all_finished && frontier.tally.undecided == 0 &&
                         undecided_below == 0;

  // Gathered in the pieces' order: the budget's leftovers are undecided (from
  // the top of each stack: the boxes the search was working on).
  std::vector<std::vector<double>> packed(deal.owner.size());
  for (std::size_t i = 0; i < deal.owner.size(); ++i) {
    std::unique_ptr<Subtree>& s = deal.mine[i];
    if (!s) continue;
    if (!refuted) {
      for (auto it = s->stack.rbegin(); it != s->stack.rend(); ++it) {
        s->nodes[static_cast<std::size_t>(it->node)].kind = kUndecidedLeaf;
        s->tally.noteUndecided(*it, UndecidedReason::kBudget);
      }
      s->stack.clear();
    }
    packed[i] = packSubtree(*s, certified && search.keep_certificate);
    s.reset();
  }
  std::vector<PackedSubtree> subtrees;
  Tally tally = frontier.tally;
  for (const std::vector<double>& v : mpi::allGather(deal.owner, packed)) {
    subtrees.push_back(unpackSubtree(v));
    tally.add(subtrees.back().tally);
  }

  CertifyReport report;
  report.total = tally.total;
  report.proved = tally.proved;
  report.excluded = tally.excluded;
  report.undecided = tally.undecided;
  report.excluded_by_reason = tally.excluded_by_reason;
  report.undecided_by_reason = tally.undecided_by_reason;
  report.worst_proved_bound = tally.worst_proved_bound;
  for (const auto& [box, reason] : tally.listed)
    report.undecided_boxes.push_back(UndecidedBox{box.lo, box.hi, box.face, reason});  // the nine coordinates
  if (tally.counterexample_box) {
    report.counterexample = probeCentre(model, *tally.counterexample_box);
    if (!report.counterexample)
      throw std::logic_error("certifyLyapunov: a counterexample's box does not reproduce it");
  }

  if (report.counterexample) {
    report.verdict = Verdict::kRefuted;
  } else if (report.undecided == 0) {
    if (report.proved == 0)
      throw ParamError(fields::keyOf(&CertifyRegion::exclude_clamped),
                       "a region in which some state's step stays within the joint limits",
                       "every box of states clamps a joint at dt = " +
                           formatNumber(controller.dt_s) + " s");
    report.verdict = Verdict::kCertified;
  } else {
    report.verdict = Verdict::kUnknown;
  }
  const double region_volume = 1.0 - volumeOf(tally.excluded_at_depth);
  const double proved_volume = volumeOf(tally.proved_at_depth);
  report.proved_volume_fraction = region_volume > 0.0 ? proved_volume / region_volume : 0.0;

  if (search.keep_certificate && report.verdict == Verdict::kCertified) {
    report.certificate = certificateHeader(leg, controller, region, report.proved + report.excluded,
                                           report.worst_proved_bound, search.rotation_symmetry,
                                           search.mirror_symmetry) +
                         certificateTree(frontier, subtrees);
  }
  report.rotation_symmetry = search.rotation_symmetry;
  report.mirror_symmetry = search.mirror_symmetry;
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
    // Not stated, a moving target's annulus is dt's own (none: nothing to certify).
    if (region.target_speed_m_s > 0.0 && !region.error_min_m &&
        !errorMinBound(leg, at, region.sigma_min_m, region.target_speed_m_s, region.margin))
      return false;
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
  static_cast<StateRegion&>(falsified_region) = region;
  const MaxDtResult f = findMaxDt(leg, controller, falsified_region, falsifier);
  result.falsified_max_dt_s = f.max_dt_s;
  return result;
}

}  // namespace quadtrack::verify
