#include "ranks.hpp"

#include <cstdlib>

#ifdef COMANIP_WITH_MPI
#include <mpi.h>
#endif

namespace comanip::cli {

#ifdef COMANIP_WITH_MPI
Ranks::Ranks() {
  if (!std::getenv("OMPI_COMM_WORLD_SIZE") && !std::getenv("PMI_SIZE")) return;  // not launched by mpirun
  int inited = 0;
  MPI_Initialized(&inited);
  if (!inited) {
    MPI_Init(nullptr, nullptr);
    owned_ = true;
  }
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &size);
}
Ranks::~Ranks() {
  if (owned_) MPI_Finalize();
}
long Ranks::broadcast(long v) const {
  if (size > 1) MPI_Bcast(&v, 1, MPI_LONG, 0, MPI_COMM_WORLD);
  return v;
}
std::string Ranks::broadcast(std::string text) const {
  if (size <= 1) return text;
  long n = broadcast(static_cast<long>(text.size()));
  text.resize(static_cast<std::size_t>(n));
  if (n > 0) MPI_Bcast(text.data(), static_cast<int>(n), MPI_CHAR, 0, MPI_COMM_WORLD);
  return text;
}
void Ranks::send(const std::string& text, int tag) const {
  MPI_Send(text.data(), static_cast<int>(text.size()), MPI_CHAR, 0, tag, MPI_COMM_WORLD);
}
std::string Ranks::receive(int from, int tag) const {
  MPI_Status st;
  MPI_Probe(from, tag, MPI_COMM_WORLD, &st);
  int n = 0;
  MPI_Get_count(&st, MPI_CHAR, &n);
  std::string text(static_cast<std::size_t>(n), '\0');
  MPI_Recv(text.data(), n, MPI_CHAR, from, tag, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
  return text;
}
#else
Ranks::Ranks() = default;
Ranks::~Ranks() = default;
long Ranks::broadcast(long v) const { return v; }
std::string Ranks::broadcast(std::string text) const { return text; }
void Ranks::send(const std::string&, int) const {}
std::string Ranks::receive(int, int) const { return {}; }
#endif

std::string Ranks::all_gather(const std::string& text, int tag) const {
  if (size <= 1) return text;
  std::string all;
  if (rank == 0) {
    all = text;
    for (int r = 1; r < size; ++r) all += receive(r, tag);
  } else {
    send(text, tag);
  }
  return broadcast(all);
}

}  // namespace comanip::cli
