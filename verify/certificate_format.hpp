#pragma once
// The Lyapunov certificate file (docs/verification.md, "Certificate"): what the
// search writes and the checker reads. Only the layout is shared; the checker
// encloses every leaf with its own code.
//
//   quadtrack-lyapunov-certificate 1
//   {"leg": {...}, "controller": {...}, "region": {...}, "leaves": N, "worst_bound": b}
//   then the box tree in preorder, one node a line, the six faces' roots in
//   order 0..5: "s D" (bisected in coordinate D at splitPoint, lower half
//   first), "p B" (proved: V_after / V_before <= B on the box), "x R" (outside
//   the region: R = sigma, ball or clamped).

#include <string>

#include "quadtrack/control/controller.hpp"
#include "quadtrack/leg/leg.hpp"
#include "quadtrack/verify/certify.hpp"

namespace quadtrack::verify {

constexpr const char* kCertificateMagic = "quadtrack-lyapunov-certificate 1";

/// Where a box [lo, hi] is bisected.
inline double splitPoint(double lo, double hi) { return 0.5 * lo + 0.5 * hi; }

/// The first two lines (ending in a newline).
std::string certificateHeader(const LegParams& leg, const ControllerParams& controller,
                              const CertifyRegion& region, long leaves, double worst_bound);

}  // namespace quadtrack::verify
