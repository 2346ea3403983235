#pragma once
// The test data's folder, the example configuration's, and the files most
// CLI tests read, each named once (QUADTRACK_TEST_DATA_DIR is tests/data).

#include <string>

namespace quadtrack::test {

inline const std::string kData = QUADTRACK_TEST_DATA_DIR;
inline const std::string kExamples = QUADTRACK_TEST_DATA_DIR "/../../examples/config";
inline const std::string kLeg = kData + "/leg_ok.yaml";
inline const std::string kScenario = kData + "/scenario_ok.yaml";

}  // namespace quadtrack::test
