#pragma once
// The process group of an `mpirun -np N comanip roa|prove ...` launch (a single
// process otherwise, or in a build without COMANIP_MPI): rank 0 writes the files.
#include <string>

namespace comanip::cli {

class Ranks {
 public:
  Ranks();  ///< MPI_Init when launched by mpirun and MPI is not yet initialised
  ~Ranks();
  Ranks(const Ranks&) = delete;
  Ranks& operator=(const Ranks&) = delete;

  int rank = 0, size = 1;

  /// rank 0's v on every rank.
  long broadcast(long v) const;
  /// rank 0's text on every rank.
  std::string broadcast(std::string text) const;
  /// Sends text to rank 0 under tag (from a rank > 0).
  void send(const std::string& text, int tag) const;
  /// On rank 0: the text rank `from` sent under tag.
  std::string receive(int from, int tag) const;
  /// Every rank's text, in rank order, on every rank (rank 0 gathers, then broadcasts).
  std::string all_gather(const std::string& text, int tag) const;

 private:
  [[maybe_unused]] bool owned_ = false;  // this process called MPI_Init (unused without MPI)
};

}  // namespace comanip::cli
