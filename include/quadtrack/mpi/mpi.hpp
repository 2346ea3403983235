#pragma once
// Scale-out over MPI ranks, for the tuners and verifiers: items dealt over the
// ranks round-robin, their results gathered in item order on every rank, so a
// run on N ranks computes exactly what one process computes. A process not
// started by mpirun (or a build without MPI, QUADTRACK_WITH_MPI off) is one
// rank of one, and every call below is then a no-op.

#include <string>
#include <vector>

namespace quadtrack::mpi {

/// True when this build has MPI.
bool built();

/// Initialises MPI when the process was started by mpirun (OpenMPI's or a
/// PMI launcher's environment), once; MPI is finalised at exit. Call first in main.
void init(int* argc, char*** argv);

int rank();   // 0 .. size() - 1
int size();   // 1 without MPI
inline bool isRoot() { return rank() == 0; }

/// Whether this rank computes item `i` (i % size() == rank()).
inline bool owns(int i) { return i % size() == rank(); }

/// Every rank passes `mine`, holding for each of the n items the payload it
/// computed (items it does not own: anything, ignored); every rank gets back
/// every item's payload as its owner computed it, bit for bit.
std::vector<std::vector<double>> allGather(int n, const std::vector<std::vector<double>>& mine);
/// The same with item i computed by rank owner[i] (the same table on every rank).
std::vector<std::vector<double>> allGather(const std::vector<int>& owner,
                                           const std::vector<std::vector<double>>& mine);

/// Rank 0's `text` on every rank.
std::string broadcast(const std::string& text);

}  // namespace quadtrack::mpi
