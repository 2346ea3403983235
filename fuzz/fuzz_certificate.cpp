// The certificate reader of `verify check-certificate` (verify::checkCertificate,
// the text as verify::checkCertificateFile reads it) for the leg and controller
// of fuzz/seeds/certificate/patch.cert (tests/data/verify/leg_patch.yaml).
// A malformed or wrong certificate is a CertificateError whose message, which
// the CLI prints after the file and line, is one line; a certificate the
// checker accepts is a result.

#include "fuzz/fuzz_support.hpp"
#include "quadtrack/io/config.hpp"
#include "quadtrack/verify/certify.hpp"

namespace {

// tests/data/verify/leg_patch.yaml: the leg and controller the seed certifies.
constexpr const char* kPatchLeg =
    "leg: {a: [0.02, 0.06, 0.10], joint_limits: [[-0.2, 0.2], [0.55, 0.95], [-2.5, -2.1]], "
    "home: [0.0, 0.7854, -2.3562]}\n"
    "controller:\n"
    "  K: [5, 5, 5]\n"
    "  dt: 0.001\n"
    "  duration: 3.0\n"
    "  integrator: rk4\n"
    "  damping: {sigma_threshold: 0.005, lambda_max: 0.005}\n";

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace quadtrack;
  static const io::LegConfig config = io::parseLegConfig(kPatchLeg, "leg_patch.yaml");
  try {
    verify::checkCertificate(config.leg, config.controller, fuzz::text(data, size));
  } catch (const verify::CertificateError& e) {
    fuzz::requireOneLine(e.what());
  }
  return 0;
}
