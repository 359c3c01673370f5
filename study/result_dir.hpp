// One run per result directory. A result directory (results/<name>/, or --out) holds the files of
// one run of one command: its data files and, written last, its marker (summary.json for run and
// replay, sweep.json, gate.json, allan.json), whose `run` object carries the run's id (`run_id`)
// and a manifest of every other file of the run with its size and FNV-1a 64 hash (`files`). So "the
// marker exists and its manifest matches the files" means the directory holds exactly one complete
// run; without the marker it holds none.
//
// ResultDir, held for the run's lifetime, makes that true:
// - Lock: DIR/.insmc.lock held with flock(LOCK_EX | LOCK_NB). The kernel drops it when the holder
//   dies, however it dies, so a killed run leaves no stale lock. A second run into a directory a
//   live run holds is refused at once (ResultDirBusy, naming the directory and the holder's pid and
//   command, which the lock file holds) and writes nothing there. flock locks belong to an open
//   file, so two ResultDirs of one process exclude each other too; the descriptor is close-on-exec,
//   so the report scripts insmc starts do not inherit the lock.
// - Run id: 16 hex digits from the clock, the pid and std::random_device. Every temporary of the
//   run is DIR/.NAME.<run id>.tmp (study::AtomicFile), so two processes never write one temporary.
// - Cleanup (clean(), before the run writes anything): the previous run's marker first, so an
//   interrupted cleanup never leaves a directory looking complete; then the data files its
//   manifest lists; the files a run that died before its marker had committed (its journal,
//   below); the previous report (the files report_files.json lists, which the report scripts
//   write, and the command's own report names); stale DIR/.*.tmp of dead runs (no live run can own
//   one: we hold the lock). Files it does not know, a user's notes, stay.
// - Journal: before it removes or commits a file, the run appends its name to the lock file. A run
//   killed at any point leaves that list behind, unlocked, and the next run's cleanup removes what
//   it names; at release the lock file is removed once the marker is committed (or when none of
//   the files it names exists), so a finished directory holds no hidden file.
// - Commit: data files are renamed into place as they complete; commitMarker() writes the marker
//   last, with the run id and the manifest of the files committed so far, in commit order.
//
// MPI: only rank 0 writes, so only rank 0 opens a ResultDir (study/run.cpp, app/sweep_cmd.cpp).
#pragma once

#include <cstdint>
#include <filesystem>
#include <mutex>
#include <optional>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace study {

// A live run holds the directory. what(): "DIR: ... (pid N: COMMAND) ...".
class ResultDirBusy : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class ResultDir {
 public:
  static constexpr const char* kLockName = ".insmc.lock";
  static constexpr const char* kReportFilesName = "report_files.json";  // written by analysis/report/*.py

  // Creates DIR, locks it (ResultDirBusy if a live run holds it) and makes the run id; nothing of
  // the previous run is removed yet (clean()). `marker`: the file whose presence says the run
  // completed; `report_names`: files a report of this directory may have written that
  // report_files.json need not list ("report.html", "allan.png").
  ResultDir(std::filesystem::path dir, std::string marker, std::vector<std::string> report_names = {});
  ResultDir(const ResultDir&) = delete;
  ResultDir& operator=(const ResultDir&) = delete;
  // Releases the lock (removing the lock file when it has nothing left to say; see above).
  ~ResultDir();

  const std::filesystem::path& path() const { return dir_; }
  const std::string& runId() const { return run_id_; }
  const std::string& marker() const { return marker_; }

  // Removes the previous run's files (see above). Idempotent; the first AtomicFile into DIR calls
  // it if the command has not, so no file of this run can be removed by it.
  void clean();

  // The files committed so far by this run (AtomicFiles into DIR), in commit order, each as
  // {"name", "bytes", "fnv1a64"} read back from the disk.
  nlohmann::json manifest() const;

  // Sets marker["run"]["run_id"] and marker["run"]["files"] (the manifest; "run" is created if
  // absent) and writes DIR/<marker> atomically as the run's last file. Once only.
  void commitMarker(nlohmann::json& marker);
  bool committed() const { return marker_committed_; }

  // Called by AtomicFile (study/files.cpp) through the functions in `detail`.
  void beforeCommit(const std::string& name);
  void afterCommit(const std::string& name);

 private:
  void journal(const std::string& name);  // appends "file NAME" to the lock file, once per name
  bool removeFile(const std::string& name);

  std::filesystem::path dir_;
  std::string marker_;
  std::vector<std::string> report_names_;
  std::string run_id_;
  int lock_fd_ = -1;
  bool created_dir_ = false;
  bool cleaned_ = false;
  bool marker_committed_ = false;
  std::vector<std::string> inherited_;  // files a dead run journalled
  std::set<std::string> journalled_;
  std::vector<std::string> committed_files_;
  mutable std::mutex mutex_;  // AtomicFiles may commit from several threads
};

// A fresh id: 16 lower-case hex digits from the clock, the pid, a process counter and
// std::random_device.
std::string newRunId();

// What a reader checks: "" if DIR/marker exists, parses, has run.run_id and run.files, and every
// file the manifest lists exists with that size and FNV-1a 64; else what is wrong, in words.
std::string checkResultDir(const std::filesystem::path& dir, const std::string& marker);

// A manifest or report_files.json entry may name only a plain file of the directory itself.
bool isPlainFileName(const std::string& name);

namespace detail {
// AtomicFile's hooks. The run id of the ResultDir open on `dir` in this process (after running
// its clean()), or nullopt.
std::optional<std::string> runIdOfOpenResultDir(const std::filesystem::path& dir);
// The file `name` of that run (matched by its id, so a ResultDir closed meanwhile is skipped).
void beforeCommit(const std::filesystem::path& dir, const std::string& run_id, const std::string& name);
void afterCommit(const std::filesystem::path& dir, const std::string& run_id, const std::string& name);
}  // namespace detail

}  // namespace study
