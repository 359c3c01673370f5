#include "study/result_dir.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <ctime>
#include <fstream>
#include <map>
#include <random>
#include <regex>
#include <sstream>

#include "study/files.hpp"

namespace study {

namespace fs = std::filesystem;

namespace {

// ---- The ResultDirs open in this process, for AtomicFile ----

std::mutex g_open_mutex;
std::map<std::string, ResultDir*> g_open;  // key: the directory's canonical path

std::string dirKey(const fs::path& dir) {
  std::error_code ec;
  fs::path p = fs::weakly_canonical(fs::absolute(dir), ec);
  if (ec) p = fs::absolute(dir).lexically_normal();
  std::string s = p.string();
  while (s.size() > 1 && s.back() == '/') s.pop_back();
  return s;
}

std::string readText(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

std::string readFd(int fd) {
  std::string out;
  char buf[4096];
  off_t off = 0;
  for (;;) {
    const ssize_t n = ::pread(fd, buf, sizeof buf, off);
    if (n <= 0) break;
    out.append(buf, static_cast<std::size_t>(n));
    off += n;
  }
  return out;
}

void writeAll(int fd, const std::string& text, const fs::path& what) {
  const char* p = text.data();
  std::size_t left = text.size();
  while (left > 0) {
    const ssize_t n = ::write(fd, p, left);
    if (n < 0) {
      if (errno == EINTR) continue;
      throw std::runtime_error(what.string() + ": write failed: " + std::strerror(errno));
    }
    p += n;
    left -= static_cast<std::size_t>(n);
  }
}

// The command line of this process, for the lock file: a refused run names what holds the directory.
std::string commandLine() {
  std::string s = readText("/proc/self/cmdline");
  for (char& c : s)
    if (c == '\0' || c == '\n') c = ' ';
  while (!s.empty() && s.back() == ' ') s.pop_back();
  if (s.size() > 400) s = s.substr(0, 400) + " ...";
  return s.empty() ? "unknown" : s;
}

std::string utcNow() {
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

// "key value" lines of the lock file.
std::string lockField(const std::string& text, const std::string& key) {
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);)
    if (line.rfind(key + " ", 0) == 0) return line.substr(key.size() + 1);
  return "";
}

std::vector<std::string> journalledNames(const std::string& text) {
  std::vector<std::string> names;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);)
    if (line.rfind("file ", 0) == 0 && isPlainFileName(line.substr(5))) names.push_back(line.substr(5));
  return names;
}

// Names in a JSON array of strings or of {"name": ...} objects; anything else is skipped.
void namesFrom(const nlohmann::json& list, std::vector<std::string>& names) {
  if (!list.is_array()) return;
  for (const auto& e : list) {
    std::string n;
    if (e.is_string()) n = e.get<std::string>();
    else if (e.is_object() && e.contains("name") && e["name"].is_string()) n = e["name"].get<std::string>();
    if (isPlainFileName(n)) names.push_back(n);
  }
}

std::optional<nlohmann::json> readJson(const fs::path& p) {
  std::error_code ec;
  if (!fs::is_regular_file(p, ec)) return std::nullopt;
  try {
    return nlohmann::json::parse(readText(p));
  } catch (const nlohmann::json::exception&) {
    return std::nullopt;
  }
}

// A temporary of ours: DIR/.NAME.tmp (before run ids) or DIR/.NAME.<id>.tmp.
bool isTemporaryName(const std::string& n) {
  return n.size() > 5 && n[0] == '.' && n.compare(n.size() - 4, 4, ".tmp") == 0 && n != ResultDir::kLockName;
}

}  // namespace

bool isPlainFileName(const std::string& name) {
  return !name.empty() && name != "." && name != ".." && name.find('/') == std::string::npos &&
         name.find('\0') == std::string::npos && name != ResultDir::kLockName;
}

std::string newRunId() {
  static std::atomic<std::uint64_t> counter{0};
  std::random_device rd;
  const auto now = static_cast<std::uint64_t>(std::chrono::system_clock::now().time_since_epoch().count());
  std::uint64_t x = now ^ (static_cast<std::uint64_t>(::getpid()) << 40) ^ (counter.fetch_add(1) << 20) ^
                    ((static_cast<std::uint64_t>(rd()) << 32) | rd());
  // splitmix64's finaliser: every input bit reaches every output digit.
  x ^= x >> 30;
  x *= 0xbf58476d1ce4e5b9ull;
  x ^= x >> 27;
  x *= 0x94d049bb133111ebull;
  x ^= x >> 31;
  return hex64(x);
}

// ---- ResultDir ----

ResultDir::ResultDir(fs::path dir, std::string marker, std::vector<std::string> report_names)
    : dir_(std::move(dir)), marker_(std::move(marker)), report_names_(std::move(report_names)), run_id_(newRunId()) {
  if (!isPlainFileName(marker_)) throw std::logic_error("ResultDir: bad marker name '" + marker_ + "'");
  std::error_code ec;
  created_dir_ = !fs::exists(dir_, ec);
  fs::create_directories(dir_, ec);
  if (ec || !fs::is_directory(dir_)) throw std::runtime_error(dir_.string() + ": cannot create the result directory" +
                                                              (ec ? ": " + ec.message() : std::string()));
  const fs::path lock = dir_ / kLockName;
  // A finishing holder unlinks the lock file while it still holds it; whoever locked that inode in
  // between sees it is no longer the file at the path, and starts again on the new one.
  for (int attempt = 0; lock_fd_ < 0; ++attempt) {
    if (attempt == 100) throw std::runtime_error(lock.string() + ": cannot lock: the lock file keeps changing");
    const int fd = ::open(lock.c_str(), O_RDWR | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
    if (fd < 0) throw std::runtime_error(lock.string() + ": cannot open the lock file: " + std::strerror(errno));
    if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
      const int err = errno;
      const std::string holder = err == EWOULDBLOCK ? readFd(fd) : "";
      ::close(fd);
      if (err != EWOULDBLOCK) throw std::runtime_error(lock.string() + ": flock: " + std::strerror(err));
      const std::string pid = lockField(holder, "pid"), cmd = lockField(holder, "command"),
                        started = lockField(holder, "started");
      throw ResultDirBusy(dir_.string() + ": another insmc run is writing this result directory (" +
                          (pid.empty() ? std::string("pid unknown: it is just starting")
                                       : "pid " + pid + (started.empty() ? "" : ", started " + started) +
                                             (cmd.empty() ? "" : ": " + cmd)) +
                          "); refused, nothing written there. Wait for it to end, or write elsewhere (--out)");
    }
    struct stat held {}, named {};
    if (::fstat(fd, &held) == 0 && ::stat(lock.c_str(), &named) == 0 && held.st_ino == named.st_ino &&
        held.st_dev == named.st_dev) {
      lock_fd_ = fd;
    } else {
      ::close(fd);
    }
  }
  try {
    // What a dead run left (its journal) becomes the first entries of ours, so it is not
    // forgotten if this run dies too.
    inherited_ = journalledNames(readFd(lock_fd_));
    if (::ftruncate(lock_fd_, 0) != 0) throw std::runtime_error(lock.string() + ": ftruncate: " + std::strerror(errno));
    std::string head = "insmc result directory lock (study/result_dir.hpp): held while a run writes here\n";
    head += "pid " + std::to_string(::getpid()) + "\n";
    head += "run_id " + run_id_ + "\n";
    head += "started " + utcNow() + "\n";
    head += "command " + commandLine() + "\n";
    writeAll(lock_fd_, head, lock);
    for (const std::string& n : inherited_) journal(n);
  } catch (...) {
    ::close(lock_fd_);  // no destructor runs for a constructor that throws: release the lock here
    throw;
  }
  const std::lock_guard<std::mutex> g(g_open_mutex);
  g_open[dirKey(dir_)] = this;
}

ResultDir::~ResultDir() {
  {
    const std::lock_guard<std::mutex> g(g_open_mutex);
    const auto it = g_open.find(dirKey(dir_));
    if (it != g_open.end() && it->second == this) g_open.erase(it);
  }
  if (lock_fd_ < 0) return;
  bool needed = false;  // does the journal still name a file the next run must remove?
  if (!marker_committed_) {
    std::error_code ec;
    for (const std::string& n : journalled_) needed = needed || fs::exists(dir_ / n, ec);
  }
  // Unlinked while still locked: see the constructor for the one who opened it meanwhile.
  if (!needed) ::unlink((dir_ / kLockName).c_str());
  ::close(lock_fd_);
  if (created_dir_) {
    std::error_code ec;
    if (fs::is_empty(dir_, ec) && !ec) fs::remove(dir_, ec);  // a run that wrote nothing leaves nothing
  }
}

void ResultDir::journal(const std::string& name) {
  if (!journalled_.insert(name).second) return;
  writeAll(lock_fd_, "file " + name + "\n", dir_ / kLockName);
}

bool ResultDir::removeFile(const std::string& name) {
  std::error_code ec;
  const fs::file_status st = fs::symlink_status(dir_ / name, ec);
  // Only files: a directory of the user's that happens to carry a listed name is not ours.
  if (ec || !(fs::is_regular_file(st) || fs::is_symlink(st))) return false;
  fs::remove(dir_ / name, ec);
  if (ec) throw std::runtime_error((dir_ / name).string() + ": cannot remove the previous run's file: " + ec.message());
  return true;
}

void ResultDir::clean() {
  const std::lock_guard<std::mutex> g(mutex_);
  if (cleaned_) return;
  std::vector<std::string> data, report;
  if (const auto old = readJson(dir_ / marker_); old && old->is_object() && old->contains("run") && (*old)["run"].is_object())
    namesFrom((*old)["run"].value("files", nlohmann::json()), data);
  data.insert(data.end(), inherited_.begin(), inherited_.end());
  const auto listed = readJson(dir_ / kReportFilesName);
  if (listed && listed->is_object()) namesFrom(listed->value("files", nlohmann::json()), report);
  report.insert(report.end(), report_names_.begin(), report_names_.end());
  // A report from before report_files.json: its own links name the PNGs it wrote beside it.
  std::error_code ec;
  if (!listed && fs::is_regular_file(dir_ / "report.html", ec)) {
    const std::string html = readText(dir_ / "report.html");
    static const std::regex png(R"re(href="([^"/\\]+\.png)")re");
    for (std::sregex_iterator it(html.begin(), html.end(), png), end; it != end; ++it)
      if (isPlainFileName((*it)[1].str())) report.push_back((*it)[1].str());
    report.emplace_back("report.html");
  }
  std::vector<std::string> order = {marker_};  // the marker first: never a complete-looking directory
  order.insert(order.end(), data.begin(), data.end());
  order.insert(order.end(), report.begin(), report.end());
  order.emplace_back(kReportFilesName);
  // Journalled before anything goes, so a run killed halfway leaves the rest to the next one.
  for (const std::string& n : order)
    if (fs::exists(fs::symlink_status(dir_ / n, ec))) journal(n);
  for (const std::string& n : order) removeFile(n);
  for (const auto& e : fs::directory_iterator(dir_, ec)) {
    const std::string n = e.path().filename().string();
    if (isTemporaryName(n)) removeFile(n);
  }
  cleaned_ = true;
}

void ResultDir::beforeCommit(const std::string& name) {
  const std::lock_guard<std::mutex> g(mutex_);
  journal(name);
}

void ResultDir::afterCommit(const std::string& name) {
  const std::lock_guard<std::mutex> g(mutex_);
  if (std::find(committed_files_.begin(), committed_files_.end(), name) == committed_files_.end())
    committed_files_.push_back(name);
}

nlohmann::json ResultDir::manifest() const {
  std::vector<std::string> names;
  {
    const std::lock_guard<std::mutex> g(mutex_);
    names = committed_files_;
  }
  nlohmann::json files = nlohmann::json::array();
  for (const std::string& n : names) {
    std::error_code ec;
    const auto bytes = fs::file_size(dir_ / n, ec);
    if (ec) throw std::runtime_error((dir_ / n).string() + ": committed by this run but gone: " + ec.message());
    files.push_back({{"name", n}, {"bytes", bytes}, {"fnv1a64", fileFnv1a64Hex(dir_ / n)}});
  }
  return files;
}

void ResultDir::commitMarker(nlohmann::json& marker) {
  if (marker_committed_) throw std::logic_error(dir_.string() + ": the marker " + marker_ + " is committed already");
  clean();  // a command that wrote nothing else still removes the previous run
  if (!marker.is_object()) throw std::logic_error("ResultDir::commitMarker: the marker must be a JSON object");
  nlohmann::json& run = marker["run"];
  if (run.is_null()) run = nlohmann::json::object();
  if (!run.is_object()) throw std::logic_error("ResultDir::commitMarker: the marker's \"run\" is not an object");
  run["run_id"] = run_id_;
  run["files"] = manifest();
  {
    const std::lock_guard<std::mutex> g(mutex_);
    journal(marker_);
  }
  AtomicFile f(dir_ / marker_, run_id_);  // the explicit id: the marker is not in its own manifest
  f.stream() << marker.dump(2) << "\n";
  f.commit();
  marker_committed_ = true;
}

std::string checkResultDir(const fs::path& dir, const std::string& marker) {
  const fs::path m = dir / marker;
  std::error_code ec;
  if (!fs::is_regular_file(m, ec)) return m.string() + ": missing: no complete run in " + dir.string();
  const auto j = readJson(m);
  if (!j || !j->is_object()) return m.string() + ": not a JSON object";
  if (!j->contains("run") || !(*j)["run"].is_object()) return m.string() + ": no \"run\" object";
  const nlohmann::json& run = (*j)["run"];
  if (!run.contains("run_id") || !run["run_id"].is_string()) return m.string() + ": no run.run_id";
  if (!run.contains("files") || !run["files"].is_array()) return m.string() + ": no run.files manifest";
  for (const auto& e : run["files"]) {
    if (!e.is_object() || !e.contains("name") || !e["name"].is_string() || !isPlainFileName(e["name"].get<std::string>()))
      return m.string() + ": a run.files entry without a plain file name: " + e.dump();
    const std::string n = e["name"].get<std::string>();
    if (!fs::is_regular_file(dir / n, ec)) return (dir / n).string() + ": listed in " + marker + " but missing";
    const auto bytes = fs::file_size(dir / n, ec);
    if (!e.contains("bytes") || !e["bytes"].is_number_unsigned() || e["bytes"].get<std::uintmax_t>() != bytes)
      return (dir / n).string() + ": " + std::to_string(bytes) + " bytes, " + marker + " says " + e.value("bytes", nlohmann::json()).dump();
    const std::string h = fileFnv1a64Hex(dir / n);
    if (e.value("fnv1a64", std::string()) != h)
      return (dir / n).string() + ": FNV-1a 64 " + h + ", " + marker + " says " + e.value("fnv1a64", nlohmann::json()).dump();
  }
  return "";
}

// ---- AtomicFile's hooks ----

namespace detail {

std::optional<std::string> runIdOfOpenResultDir(const fs::path& dir) {
  const std::lock_guard<std::mutex> g(g_open_mutex);
  const auto it = g_open.find(dirKey(dir));
  if (it == g_open.end()) return std::nullopt;
  it->second->clean();
  return it->second->runId();
}

namespace {
ResultDir* openWithId(const fs::path& dir, const std::string& run_id) {
  const auto it = g_open.find(dirKey(dir));
  return it != g_open.end() && it->second->runId() == run_id ? it->second : nullptr;
}
}  // namespace

void beforeCommit(const fs::path& dir, const std::string& run_id, const std::string& name) {
  const std::lock_guard<std::mutex> g(g_open_mutex);
  if (ResultDir* rd = openWithId(dir, run_id)) rd->beforeCommit(name);
}

void afterCommit(const fs::path& dir, const std::string& run_id, const std::string& name) {
  const std::lock_guard<std::mutex> g(g_open_mutex);
  if (ResultDir* rd = openWithId(dir, run_id)) rd->afterCommit(name);
}

}  // namespace detail

}  // namespace study
