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
//   A proved leaf may name the form that proved it in the search, "p B F"
//   (F = m: the mean-value form alone, d: the direct form met with the
//   mean-value form, a: the affine form): a hint that only orders what the
//   checker tries, never a part of what it accepts.
//   With "rotation_symmetry": true in the claim's line the first joint is held
//   at rotationReading(leg) in every box (its coordinate is never split), and
//   the claim for its other readings follows by the rotation about its axis
//   (docs/verification.md, "Rotational symmetry").
//   With "mirror_symmetry": true the six roots are kMirrorRoots (theta3 >= 0
//   and e_y >= 0 only), and the claim for the other states follows by two
//   reflections (docs/verification.md, "Mirror symmetry").

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <utility>

#include "quadtrack/control/controller.hpp"
#include "quadtrack/leg/leg.hpp"
#include "quadtrack/verify/certify.hpp"

namespace quadtrack::verify {

constexpr const char* kCertificateMagic = "quadtrack-lyapunov-certificate 1";

/// The enclosure that proved a leaf (docs/verification.md, "Certificate"): the
/// checker tries it first; a leaf is accepted on the same terms whatever it names.
enum class ProofForm : std::uint8_t { kMeanValue, kDirect, kAffine, kSecondOrder };
// Its letter in the certificate, in the enumeration's order.
inline constexpr std::array<std::pair<ProofForm, char>, 4> kProofFormLetters{
    {{ProofForm::kMeanValue, 'm'}, {ProofForm::kDirect, 'd'}, {ProofForm::kAffine, 'a'}, {ProofForm::kSecondOrder, 'q'}}};
static_assert(kProofFormLetters[0].first == ProofForm::kMeanValue && kProofFormLetters[1].first == ProofForm::kDirect &&
              kProofFormLetters[2].first == ProofForm::kAffine && kProofFormLetters[3].first == ProofForm::kSecondOrder);
inline char proofFormLetter(ProofForm form) { return kProofFormLetters.at(static_cast<std::size_t>(form)).second; }
/// The form a certificate's word names; none for another word.
inline std::optional<ProofForm> proofFormOf(std::string_view word) {
  for (const auto& [f, letter] : kProofFormLetters)
    if (word.size() == 1 && word[0] == letter) return f;
  return std::nullopt;
}

/// Where a box [lo, hi] is bisected.
inline double splitPoint(double lo, double hi) { return 0.5 * lo + 0.5 * hi; }

/// The first joint's reading at which a rotation-symmetric certificate's boxes hold it.
inline double rotationReading(const LegParams& leg) { return 0.5 * leg.q_min_rad(0) + 0.5 * leg.q_max_rad(0); }

/// A mirror-symmetric certificate's roots, in order: the faces with e_y >= 0,
/// each box's face coordinate `coordinate` (3 or 4, the free coordinate that
/// is c_y, or on the face e_y = +1 its c_x) cut to [lo, hi] (the other one
/// [-1, 1]), and theta3 in [0, q_max]. The face e_y = +1 is cut in two so that
/// every root is half a face, as without the symmetry: a leaf at depth d is
/// 2^-d / 6 of the box space either way.
struct MirrorRoot {
  int face, coordinate;
  double lo, hi;
};
inline constexpr std::array<MirrorRoot, 6> kMirrorRoots{{{0, 3, 0.0, 1.0},
                                                         {1, 3, 0.0, 1.0},
                                                         {2, 3, -1.0, 0.0},
                                                         {2, 3, 0.0, 1.0},
                                                         {4, 4, 0.0, 1.0},
                                                         {5, 4, 0.0, 1.0}}};

/// The first two lines (ending in a newline).
std::string certificateHeader(const LegParams& leg, const ControllerParams& controller,
                              const CertifyRegion& region, long leaves, double worst_bound,
                              bool rotation_symmetry = false, bool mirror_symmetry = false);

}  // namespace quadtrack::verify
