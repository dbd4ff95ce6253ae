// The MPI layer (mpi.hpp).
#include "metrobot/core/mpi.hpp"

#include <algorithm>
#include <cstdlib>
#include <numeric>

#include <mpi.h>

namespace metrobot::mpi {

namespace {
bool g_started = false;
int g_rank = 0, g_size = 1;

bool launched_by_mpirun() {
  for (const char* v : {"OMPI_COMM_WORLD_SIZE", "PMIX_RANK", "PMI_RANK"})
    if (std::getenv(v)) return true;
  return false;
}
}  // namespace

void init(int* argc, char*** argv) {
  if (g_started || !launched_by_mpirun()) return;
  int provided = 0;  // worker threads exist, only the main thread calls MPI
  MPI_Init_thread(argc, argv, MPI_THREAD_FUNNELED, &provided);
  g_started = true;
  MPI_Comm_rank(MPI_COMM_WORLD, &g_rank);
  MPI_Comm_size(MPI_COMM_WORLD, &g_size);
}

void finalize() {
  if (!g_started) return;
  MPI_Finalize();
  g_started = false;
}

int rank() { return g_rank; }
int size() { return g_size; }
bool active() { return g_size > 1; }
bool is_root() { return g_rank == 0; }

namespace {
/// Each rank's `mine` (a contiguous container of `type`) at rank 0, in rank order.
template <class Container>
std::vector<Container> gather_any(const Container& mine, MPI_Datatype type) {
  if (!g_started || g_size == 1) return {mine};
  const int n = int(mine.size());
  std::vector<int> counts(static_cast<size_t>(g_size), 0), offsets(static_cast<size_t>(g_size), 0);
  MPI_Gather(&n, 1, MPI_INT, counts.data(), 1, MPI_INT, 0, MPI_COMM_WORLD);
  Container all;
  if (g_rank == 0) {
    std::partial_sum(counts.begin(), counts.end() - 1, offsets.begin() + 1);
    all.resize(size_t(offsets.back() + counts.back()));
  }
  MPI_Gatherv(mine.data(), n, type, all.data(), counts.data(), offsets.data(), type, 0, MPI_COMM_WORLD);
  if (g_rank != 0) return {};
  std::vector<Container> out;
  for (int r = 0; r < g_size; ++r)
    out.emplace_back(all.begin() + offsets[size_t(r)], all.begin() + offsets[size_t(r)] + counts[size_t(r)]);
  return out;
}
}  // namespace

std::vector<std::vector<double>> gather(const std::vector<double>& mine) { return gather_any(mine, MPI_DOUBLE); }

std::vector<std::string> gather_text(const std::string& mine) { return gather_any(mine, MPI_CHAR); }

void abort(int code) {
  if (g_started) MPI_Abort(MPI_COMM_WORLD, code);
  std::exit(code);
}

std::vector<int> share(const std::vector<double>& costs, int ranks, int rank) {
  std::vector<int> order(costs.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return costs[size_t(a)] > costs[size_t(b)]; });
  std::vector<double> load(size_t(std::max(1, ranks)), 0.0);
  std::vector<int> mine;
  for (int i : order) {
    const size_t r = size_t(std::min_element(load.begin(), load.end()) - load.begin());
    load[r] += costs[size_t(i)];
    if (int(r) == rank) mine.push_back(i);
  }
  std::sort(mine.begin(), mine.end());
  return mine;
}

}  // namespace metrobot::mpi
