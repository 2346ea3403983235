// The stop points of the verifier's calls that are not built on parallelFor
// (quadtrack/common/stop.hpp): the reach envelope's directions and a
// certificate's lines. A stop request ends them with Stopped (the Python
// module's Ctrl-C, docs/python.md); once cleared, the same call gives its result.

#include <doctest/doctest.h>

#include "quadtrack/common/stop.hpp"
#include "quadtrack/paper/paper.hpp"
#include "quadtrack/verify/certify.hpp"
#include "quadtrack/verify/reach.hpp"

using namespace quadtrack;
using namespace quadtrack::verify;

TEST_CASE("a stop request ends a reach envelope with Stopped, cleared, the envelope is whole") {
  ReachParams params;
  params.directions = 8;
  requestStop();
  CHECK_THROWS_AS(reachEnvelope(paper::leg(), params), Stopped);
  clearStopRequest();
  CHECK(reachEnvelope(paper::leg(), params).directions.size() == 8);
}

TEST_CASE("a stop request ends a certificate check with Stopped, cleared, the certificate checks") {
  // A small patch around the paper leg's home (tests/data/verify/leg_patch.yaml), certified in a moment.
  LegParams leg = paper::leg();
  leg.q_min_rad = Eigen::Vector3d(-0.2, 0.55, -2.5);
  leg.q_max_rad = Eigen::Vector3d(0.2, 0.95, -2.1);
  CertifyRegion region;
  region.radius_m = 0.002;
  region.sigma_min_m = 0.04;
  region.exclude_clamped = true;
  CertifySearch search;
  search.time_limit_s = 60.0;
  search.keep_certificate = true;
  const CertifyReport r = certifyLyapunov(leg, paper::controller(), region, search);
  REQUIRE(r.verdict == Verdict::kCertified);
  requestStop();
  CHECK_THROWS_AS(checkCertificate(leg, paper::controller(), r.certificate), Stopped);
  clearStopRequest();
  CHECK(checkCertificate(leg, paper::controller(), r.certificate).proved == r.proved);
}
