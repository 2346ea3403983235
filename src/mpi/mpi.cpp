#include "quadtrack/mpi/mpi.hpp"

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <stdexcept>
#include <thread>

#ifdef QUADTRACK_WITH_MPI
#include <mpi.h>
#endif

namespace quadtrack::mpi {

namespace {
int g_rank = 0;
int g_size = 1;
bool g_active = false;

#ifdef QUADTRACK_WITH_MPI
void finalize() {
  int finalized = 0;
  MPI_Finalized(&finalized);
  if (!finalized) MPI_Finalize();
}

void check(int code, const char* what) {
  if (code != MPI_SUCCESS) throw std::runtime_error(std::string("MPI: ") + what + " failed");
}

// Waits for a non-blocking collective, sleeping between tests: a rank that
// finished its share early must not spin (MPI's blocking collectives poll at
// full speed) on the cores the ranks still working need, as under
// --oversubscribe or on a machine shared with other work.
void waitPolitely(MPI_Request* request, const char* what) {
  std::chrono::microseconds nap(20);
  for (;;) {
    int done = 0;
    check(MPI_Test(request, &done, MPI_STATUS_IGNORE), what);
    if (done) return;
    std::this_thread::sleep_for(nap);
    nap = std::min(2 * nap, std::chrono::microseconds(1000));
  }
}
#endif
}  // namespace

bool built() {
#ifdef QUADTRACK_WITH_MPI
  return true;
#else
  return false;
#endif
}

void init(int* argc, char*** argv) {
#ifdef QUADTRACK_WITH_MPI
  if (g_active) return;
  // Only under a launcher: a plain run stays a plain process (no MPI start-up).
  const bool launched = std::getenv("OMPI_COMM_WORLD_SIZE") || std::getenv("PMIX_RANK") ||
                        std::getenv("PMI_SIZE");
  if (!launched) return;
  int provided = 0;
  // The worker threads of parallelFor never call MPI: the main thread does.
  MPI_Init_thread(argc, argv, MPI_THREAD_FUNNELED, &provided);
  MPI_Comm_rank(MPI_COMM_WORLD, &g_rank);
  MPI_Comm_size(MPI_COMM_WORLD, &g_size);
  g_active = true;
  std::atexit(finalize);
#else
  (void)argc;
  (void)argv;
#endif
}

int rank() { return g_rank; }
int size() { return g_size; }

std::vector<std::vector<double>> allGather(int n, const std::vector<std::vector<double>>& mine) {
  std::vector<int> owner(static_cast<std::size_t>(std::max(n, 0)));
  for (int i = 0; i < n; ++i) owner[static_cast<std::size_t>(i)] = i % g_size;
  return allGather(owner, mine);
}

std::vector<std::vector<double>> allGather(const std::vector<int>& owner,
                                           const std::vector<std::vector<double>>& mine) {
  if (g_size == 1 || !g_active) return mine;
#ifdef QUADTRACK_WITH_MPI
  const std::size_t n = owner.size();
  // This rank's items, each as [length, values...], in item order.
  std::vector<double> send;
  for (std::size_t i = 0; i < n; ++i) {
    if (owner[i] != g_rank) continue;
    const std::vector<double>& v = mine[i];
    send.push_back(static_cast<double>(v.size()));
    send.insert(send.end(), v.begin(), v.end());
  }
  int count = static_cast<int>(send.size());
  std::vector<int> counts(static_cast<std::size_t>(g_size)), offsets(static_cast<std::size_t>(g_size));
  MPI_Request request;
  check(MPI_Iallgather(&count, 1, MPI_INT, counts.data(), 1, MPI_INT, MPI_COMM_WORLD, &request),
        "Iallgather");
  waitPolitely(&request, "Iallgather");
  int total = 0;
  for (int r = 0; r < g_size; ++r) {
    offsets[static_cast<std::size_t>(r)] = total;
    total += counts[static_cast<std::size_t>(r)];
  }
  std::vector<double> all(static_cast<std::size_t>(total));
  check(MPI_Iallgatherv(send.data(), count, MPI_DOUBLE, all.data(), counts.data(), offsets.data(),
                        MPI_DOUBLE, MPI_COMM_WORLD, &request),
        "Iallgatherv");
  waitPolitely(&request, "Iallgatherv");
  std::vector<std::vector<double>> out(n);
  std::vector<std::size_t> at(offsets.begin(), offsets.end());
  for (std::size_t i = 0; i < n; ++i) {
    std::size_t& a = at[static_cast<std::size_t>(owner[i])];
    const std::size_t len = static_cast<std::size_t>(all[a++]);
    out[i].assign(all.begin() + static_cast<std::ptrdiff_t>(a),
                  all.begin() + static_cast<std::ptrdiff_t>(a + len));
    a += len;
  }
  return out;
#else
  return mine;
#endif
}

std::string broadcast(const std::string& text) {
  if (g_size == 1 || !g_active) return text;
#ifdef QUADTRACK_WITH_MPI
  unsigned long long length = text.size();
  check(MPI_Bcast(&length, 1, MPI_UNSIGNED_LONG_LONG, 0, MPI_COMM_WORLD), "Bcast");
  std::string out = g_rank == 0 ? text : std::string(length, '\0');
  if (length > 0) check(MPI_Bcast(out.data(), static_cast<int>(length), MPI_CHAR, 0, MPI_COMM_WORLD), "Bcast");
  return out;
#else
  return text;
#endif
}

}  // namespace quadtrack::mpi
