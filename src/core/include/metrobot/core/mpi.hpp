#pragma once
// Frequency sweeps over several processes (issue 14.4): a thin layer over MPI
// (Debian's Open MPI). metrobot starts MPI only when mpirun launched it (Open
// MPI's OMPI_COMM_WORLD_SIZE, or PMIX_RANK / PMI_RANK in the environment); a
// plain start is one process and never touches MPI. A sweep shares its
// frequencies out with share(), each rank solves its own (threaded as
// usual), gather() brings the results to rank 0, which alone writes files.
#include <string>
#include <vector>

namespace metrobot::mpi {

/// MPI_Init when launched by mpirun; otherwise nothing. Call once, first.
void init(int* argc, char*** argv);
/// MPI_Finalize when init started MPI.
void finalize();
int rank();      ///< 0 when MPI is not active
int size();      ///< 1 when MPI is not active
bool active();   ///< more than one process
bool is_root();  ///< rank() == 0
/// Each rank's `mine` at rank 0, in rank order; the other ranks get an
/// empty list. Without MPI: {mine}.
std::vector<std::vector<double>> gather(const std::vector<double>& mine);
/// The same for text (each rank's `mine` at rank 0, in rank order).
std::vector<std::string> gather_text(const std::string& mine);
/// Stops every process with `code` (a rank that failed while the others
/// would wait for it); without MPI, std::exit(code).
[[noreturn]] void abort(int code);

/// Items 0..costs.size()-1 shared out to `ranks` ranks by cost: longest
/// first onto the least loaded rank (LPT; ties to the lowest rank, so every
/// rank computes the same sharing). `rank`'s items, ascending.
std::vector<int> share(const std::vector<double>& costs, int ranks, int rank);

}  // namespace metrobot::mpi
