// Result files and their provenance, shared by every study that writes a result directory: atomic
// writes (DIR/.NAME.<id>.tmp renamed over DIR/NAME once complete), content hashes and the git
// commit for provenance, number formatting that round-trips, and the runner of the Python report
// scripts. The directory itself (its lock, run id, cleanup and manifest) is study/result_dir.hpp.
#pragma once

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <ostream>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

namespace study {

// ---- Provenance ----

// FNV-1a 64-bit (offset basis 14695981039346656037, prime 1099511628211) of the bytes. Pass the
// previous result as `h` to hash a stream piece by piece.
constexpr std::uint64_t kFnv1a64OffsetBasis = 14695981039346656037ull;
std::uint64_t fnv1a64(std::string_view bytes, std::uint64_t h = kFnv1a64OffsetBasis);
std::string hex64(std::uint64_t v);  // 16 lower-case hex digits
// FNV-1a 64 of a file's bytes as hex, read in blocks (a result file may be large). Throws
// std::runtime_error naming the file if unreadable.
std::string fileFnv1a64Hex(const std::filesystem::path& file);
// `git -C dir rev-parse HEAD`, or "unknown" if git or the repository is not there.
std::string gitCommit(const std::filesystem::path& dir);
// The project's source directory: $INSMC_SOURCE_DIR if set, else the one this was built from.
std::filesystem::path sourceDir();

// ---- The Python scripts of analysis/report/ ----

// The interpreter that sees the python3-numpy and python3-matplotlib scripts/deps installs:
// $INSMC_PYTHON if set, else Debian's /usr/bin/python3 (a python3 earlier on PATH, from pyenv or a
// venv, may not see them).
std::string reportPython();
// Runs `python <source dir>/analysis/report/<script> args...` without a shell (so paths need no
// quoting) and waits; its output and errors go to this process's. Returns "" on success, else
// "<script path> failed (exit N)" (or "cannot start ...", "signal N").
std::string runReportScript(const std::string& python, const std::string& script, const std::vector<std::string>& args);

// ---- Atomic files ----

// A file being written: the text goes to DIR/.NAME.<id>.tmp; commit() flushes, closes and renames
// it to DIR/NAME. Destroyed without commit() (an exception), the temporary is removed. Throws
// std::runtime_error naming the file on any I/O failure.
//
// The id keeps temporaries of different processes apart (two writers of one DIR/NAME never share a
// temporary). With a study::ResultDir open on DIR in this process, the id is that run's id and the
// file is one of the run's: opening it first lets the ResultDir remove the previous run's files,
// and commit() enters it in the run's journal and manifest. Otherwise (insmc trial, a gate
// baseline) the id is a fresh one per file. The second constructor takes the id as given and
// belongs to no run (ResultDir writes its marker so).
class AtomicFile {
 public:
  explicit AtomicFile(std::filesystem::path target);
  AtomicFile(std::filesystem::path target, std::string id);
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;
  ~AtomicFile();
  std::ostream& stream() { return out_; }
  void commit();
  const std::filesystem::path& target() const { return target_; }
  const std::filesystem::path& temporary() const { return tmp_; }

 private:
  void open(const std::string& id);

  std::filesystem::path target_, tmp_;
  std::ofstream out_;
  bool committed_ = false;
  bool of_run_ = false;  // a file of the ResultDir open on its directory (run id = id_)
  std::string id_;
};

void writeFileAtomic(const std::filesystem::path& target, std::string_view content);

// ---- Formatting ----

// Shortest text that reads back to the same double; "nan", "inf", "-inf" for the rest.
std::string fmt(double v);
// A double for JSON: itself if finite, else null (JSON has no NaN or infinity).
nlohmann::json jsonNumber(double v);

std::string csvLine(const std::vector<std::string>& fields);  // joined with ',' plus '\n'

}  // namespace study
