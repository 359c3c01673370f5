#include "study/files.hpp"

#include "study/result_dir.hpp"

#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <iostream>
#include <optional>
#include <sstream>
#include <stdexcept>

#ifndef INSMC_SOURCE_DIR
#define INSMC_SOURCE_DIR "."
#endif

namespace study {

namespace fs = std::filesystem;

namespace {

[[noreturn]] void ioFail(const fs::path& p, const std::string& what) {
  throw std::runtime_error(p.string() + ": " + what);
}

}  // namespace

// ---- Provenance ----

std::uint64_t fnv1a64(std::string_view bytes, std::uint64_t h) {
  for (const char c : bytes) {
    h ^= static_cast<unsigned char>(c);
    h *= 1099511628211ull;
  }
  return h;
}

std::string hex64(std::uint64_t v) {
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(v));
  return buf;
}

std::string fileFnv1a64Hex(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) ioFail(file, "cannot open for reading");
  std::array<char, 1 << 16> buf{};
  std::uint64_t h = kFnv1a64OffsetBasis;
  while (in) {
    in.read(buf.data(), buf.size());
    h = fnv1a64(std::string_view(buf.data(), static_cast<std::size_t>(in.gcount())), h);
  }
  if (in.bad()) ioFail(file, "read error");
  return hex64(h);
}

std::string gitCommit(const fs::path& dir) {
  std::string quoted = "'";
  for (const char c : dir.string()) quoted += (c == '\'') ? std::string("'\\''") : std::string(1, c);
  quoted += "'";
  const std::string cmd = "git -C " + quoted + " rev-parse HEAD 2>/dev/null";
  std::FILE* p = popen(cmd.c_str(), "r");
  if (!p) return "unknown";
  std::string out;
  char buf[128];
  while (std::fgets(buf, sizeof buf, p)) out += buf;
  const int rc = pclose(p);
  while (!out.empty() && (out.back() == '\n' || out.back() == '\r')) out.pop_back();
  if (rc != 0 || out.size() != 40) return "unknown";
  return out;
}

fs::path sourceDir() {
  if (const char* e = std::getenv("INSMC_SOURCE_DIR"); e && *e) return e;
  return INSMC_SOURCE_DIR;
}

std::string reportPython() {
  if (const char* e = std::getenv("INSMC_PYTHON"); e && *e) return e;
  return "/usr/bin/python3";
}

std::string runReportScript(const std::string& python, const std::string& script, const std::vector<std::string>& args) {
  const fs::path path = sourceDir() / "analysis" / "report" / script;
  std::vector<std::string> words = {python, path.string()};
  words.insert(words.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (std::string& w : words) argv.push_back(w.data());
  argv.push_back(nullptr);
  // What this process printed so far comes before what the script prints.
  std::cout.flush();
  std::fflush(stdout);
  pid_t pid = 0;
  const int rc = posix_spawnp(&pid, argv[0], nullptr, nullptr, argv.data(), environ);
  if (rc != 0) return "cannot start " + python + " for " + path.string() + ": " + std::strerror(rc);
  int status = 0;
  while (waitpid(pid, &status, 0) < 0)
    if (errno != EINTR) return path.string() + ": waitpid: " + std::strerror(errno);
  if (WIFEXITED(status) && WEXITSTATUS(status) == 0) return "";
  return path.string() + " failed (" +
         (WIFEXITED(status) ? "exit " + std::to_string(WEXITSTATUS(status)) : "signal " + std::to_string(WTERMSIG(status))) +
         ")";
}

// ---- Atomic files ----

AtomicFile::AtomicFile(fs::path target) : target_(std::move(target)) {
  const fs::path dir = target_.parent_path().empty() ? fs::path(".") : target_.parent_path();
  std::optional<std::string> run_id = detail::runIdOfOpenResultDir(dir);
  of_run_ = run_id.has_value();
  open(run_id ? *run_id : newRunId());
}

AtomicFile::AtomicFile(fs::path target, std::string id) : target_(std::move(target)) { open(id); }

void AtomicFile::open(const std::string& id) {
  id_ = id;
  const fs::path dir = target_.parent_path();
  std::string name = ".";  // appended piecewise: "." + string trips GCC 12's -Wrestrict false positive
  name += target_.filename().string();
  name += ".";
  name += id;
  name += ".tmp";
  tmp_ = (dir.empty() ? fs::path(".") : dir) / name;
  if (!dir.empty()) {
    std::error_code ec;
    fs::create_directories(dir, ec);
    if (ec) ioFail(dir, "cannot create directory: " + ec.message());
  }
  out_.open(tmp_, std::ios::binary | std::ios::trunc);
  if (!out_) ioFail(tmp_, "cannot open for writing");
}

AtomicFile::~AtomicFile() {
  if (!committed_) {
    out_.close();
    std::error_code ec;
    fs::remove(tmp_, ec);
  }
}

void AtomicFile::commit() {
  out_.flush();
  if (!out_) ioFail(tmp_, "write error");
  out_.close();
  if (out_.fail()) ioFail(tmp_, "close failed");
  const fs::path dir = target_.parent_path().empty() ? fs::path(".") : target_.parent_path();
  const std::string name = target_.filename().string();
  // Journalled before the rename: a run killed right after it still leaves the name behind.
  if (of_run_) detail::beforeCommit(dir, id_, name);
  std::error_code ec;
  fs::rename(tmp_, target_, ec);
  if (ec) ioFail(target_, "cannot rename " + tmp_.string() + ": " + ec.message());
  committed_ = true;
  if (of_run_) detail::afterCommit(dir, id_, name);
}

void writeFileAtomic(const fs::path& target, std::string_view content) {
  AtomicFile f(target);
  f.stream().write(content.data(), static_cast<std::streamsize>(content.size()));
  f.commit();
}

// ---- Formatting ----

std::string fmt(double v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  std::array<char, 32> buf{};
  const auto r = std::to_chars(buf.data(), buf.data() + buf.size(), v);
  return std::string(buf.data(), r.ptr);
}

nlohmann::json jsonNumber(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

std::string csvLine(const std::vector<std::string>& fields) {
  std::string s;
  for (std::size_t i = 0; i < fields.size(); ++i) {
    if (i) s += ',';
    s += fields[i];
  }
  s += '\n';
  return s;
}

}  // namespace study
