// The processes of one run. In the default build there is one process (rank 0 of 1) and every
// call is trivial; built with -DINSMC_WITH_MPI=ON, the processes are MPI_COMM_WORLD.
//
// Only what the Monte Carlo needs: rank and size, byte messages between ranks, a barrier, and
// abort. MPI is called from the main thread only (MPI_THREAD_FUNNELED); OpenMP runs inside each
// rank. A rank never writes result files: rank 0 folds every trial in trial order and writes
// them, so the results are byte-identical for any number of ranks and threads
// (mc/montecarlo.hpp).
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace mc {

class Cluster {
 public:
  // The processes of this run (initialised by ClusterSession, else a single process).
  static const Cluster& world();
  // One process alone, whatever the run has: for work a rank does by itself (a sweep point).
  static const Cluster& single();

  int rank() const { return rank_; }
  int size() const { return size_; }
  bool isRoot() const { return rank_ == 0; }
  bool distributed() const { return size_ > 1; }

  // Blocking byte messages. receive() throws std::runtime_error on a transport error.
  void send(int dest, int tag, const std::vector<char>& bytes) const;
  std::vector<char> receive(int source, int tag) const;
  void barrier() const;
  // Ends every process of the run with `code` (MPI_Abort); in a single process, std::exit.
  [[noreturn]] void abort(int code) const;

  // A description for messages and summary.json: "1 process" or "MPI, 3 ranks".
  std::string describe() const;

 private:
  friend class ClusterSession;
  int rank_ = 0;
  int size_ = 1;
};

// Owns MPI for the life of main(): MPI_Init_thread on construction, MPI_Finalize on destruction.
// Without MPI it does nothing.
class ClusterSession {
 public:
  ClusterSession(int& argc, char**& argv);
  ~ClusterSession();
  ClusterSession(const ClusterSession&) = delete;
  ClusterSession& operator=(const ClusterSession&) = delete;
};

// A byte buffer for messages of trivially copyable values and vectors of them.
class ByteWriter {
 public:
  template <class T>
  void put(const T& v) {
    const auto* p = reinterpret_cast<const char*>(&v);
    bytes_.insert(bytes_.end(), p, p + sizeof(T));
  }
  template <class T>
  void putVector(const std::vector<T>& v) {
    put<std::uint64_t>(v.size());
    const auto* p = reinterpret_cast<const char*>(v.data());
    bytes_.insert(bytes_.end(), p, p + sizeof(T) * v.size());
  }
  void putString(const std::string& s) {
    put<std::uint64_t>(s.size());
    bytes_.insert(bytes_.end(), s.begin(), s.end());
  }
  std::vector<char>& bytes() { return bytes_; }

 private:
  std::vector<char> bytes_;
};

class ByteReader {
 public:
  explicit ByteReader(const std::vector<char>& bytes) : bytes_(bytes) {}
  template <class T>
  T get() {
    T v;
    copy(&v, sizeof(T));
    return v;
  }
  template <class T>
  std::vector<T> getVector() {
    const auto n = get<std::uint64_t>();
    std::vector<T> v(n);
    copy(v.data(), sizeof(T) * n);
    return v;
  }
  std::string getString() {
    const auto n = get<std::uint64_t>();
    std::string s(n, '\0');
    copy(s.data(), n);
    return s;
  }
  bool done() const { return pos_ == bytes_.size(); }

 private:
  void copy(void* dst, std::size_t n);
  const std::vector<char>& bytes_;
  std::size_t pos_ = 0;
};

}  // namespace mc
