// Scratch files for the app tests: an empty directory of the test's own, and small files in it.
// ctest runs every test case in its own process, so the process id keeps directories apart.
#pragma once

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

namespace testfiles {

// TMPDIR/insmc_<tag>_<pid>, emptied and created.
inline std::filesystem::path freshDir(const std::string& tag) {
  const std::filesystem::path d =
      std::filesystem::temp_directory_path() / ("insmc_" + tag + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d;
}

inline std::filesystem::path writeFile(const std::filesystem::path& p, const std::string& text) {
  std::ofstream(p) << text;
  return p;
}

}  // namespace testfiles
