#pragma once
// A planted violation for tests/layers: the core may not see the CLI, nor OpenCV.
#include <opencv2/core.hpp>
#include "src/cli/cli.hpp"
