#include "mc/cluster.hpp"

#include <cstdlib>
#include <cstring>
#include <limits>
#include <stdexcept>

#ifdef INSMC_WITH_MPI
#include <mpi.h>
#endif

namespace mc {

namespace {
Cluster g_world;
#ifdef INSMC_WITH_MPI
bool g_mpi_owned = false;
#endif
}  // namespace

const Cluster& Cluster::world() { return g_world; }
const Cluster& Cluster::single() {
  static const Cluster alone;
  return alone;
}

void ByteReader::copy(void* dst, std::size_t n) {
  if (n > bytes_.size() - pos_) throw std::runtime_error("MPI message shorter than its contents (corrupt or mismatched build)");
  if (n > 0) std::memcpy(dst, bytes_.data() + pos_, n);
  pos_ += n;
}

#ifdef INSMC_WITH_MPI

namespace {
void check(int rc, const char* what) {
  if (rc == MPI_SUCCESS) return;
  char text[MPI_MAX_ERROR_STRING];
  int len = 0;
  MPI_Error_string(rc, text, &len);
  throw std::runtime_error(std::string(what) + ": " + std::string(text, static_cast<std::size_t>(len)));
}
}  // namespace

ClusterSession::ClusterSession(int& argc, char**& argv) {
  int initialised = 0;
  MPI_Initialized(&initialised);
  if (!initialised) {
    int provided = 0;
    MPI_Init_thread(&argc, &argv, MPI_THREAD_FUNNELED, &provided);
    g_mpi_owned = true;
  }
  // Errors come back as codes (turned into exceptions) instead of killing the job silently.
  MPI_Comm_set_errhandler(MPI_COMM_WORLD, MPI_ERRORS_RETURN);
  MPI_Comm_rank(MPI_COMM_WORLD, &g_world.rank_);
  MPI_Comm_size(MPI_COMM_WORLD, &g_world.size_);
}

ClusterSession::~ClusterSession() {
  if (g_mpi_owned) MPI_Finalize();
}

void Cluster::send(int dest, int tag, const std::vector<char>& bytes) const {
  // Messages carry a block of trials (a few MB); MPI counts are int, so split anything larger.
  const std::uint64_t n = bytes.size();
  check(MPI_Send(&n, 1, MPI_UINT64_T, dest, tag, MPI_COMM_WORLD), "MPI_Send");
  constexpr std::size_t kChunk = std::numeric_limits<int>::max() / 2;
  for (std::size_t off = 0; off < bytes.size(); off += kChunk) {
    const int len = static_cast<int>(std::min(kChunk, bytes.size() - off));
    check(MPI_Send(bytes.data() + off, len, MPI_CHAR, dest, tag, MPI_COMM_WORLD), "MPI_Send");
  }
}

std::vector<char> Cluster::receive(int source, int tag) const {
  std::uint64_t n = 0;
  check(MPI_Recv(&n, 1, MPI_UINT64_T, source, tag, MPI_COMM_WORLD, MPI_STATUS_IGNORE), "MPI_Recv");
  std::vector<char> bytes(n);
  constexpr std::size_t kChunk = std::numeric_limits<int>::max() / 2;
  for (std::size_t off = 0; off < bytes.size(); off += kChunk) {
    const int len = static_cast<int>(std::min(kChunk, bytes.size() - off));
    check(MPI_Recv(bytes.data() + off, len, MPI_CHAR, source, tag, MPI_COMM_WORLD, MPI_STATUS_IGNORE), "MPI_Recv");
  }
  return bytes;
}

void Cluster::barrier() const { check(MPI_Barrier(MPI_COMM_WORLD), "MPI_Barrier"); }

void Cluster::abort(int code) const {
  MPI_Abort(MPI_COMM_WORLD, code);
  std::_Exit(code);
}

std::string Cluster::describe() const { return "MPI, " + std::to_string(size_) + (size_ == 1 ? " rank" : " ranks"); }

#else

ClusterSession::ClusterSession(int&, char**&) {}
ClusterSession::~ClusterSession() = default;

void Cluster::send(int, int, const std::vector<char>&) const {
  throw std::logic_error("Cluster::send in a single-process build");
}
std::vector<char> Cluster::receive(int, int) const {
  throw std::logic_error("Cluster::receive in a single-process build");
}
void Cluster::barrier() const {}
void Cluster::abort(int code) const { std::exit(code); }
std::string Cluster::describe() const { return "1 process"; }

#endif

}  // namespace mc
