#pragma once
// CPU time of this process (all threads), for real-time factors: simulated
// time over the CPU time it took (wall time varies with the machine's load).

#include <ctime>

namespace quadtrack {

inline double cpuSeconds() { return static_cast<double>(std::clock()) / CLOCKS_PER_SEC; }

}  // namespace quadtrack
