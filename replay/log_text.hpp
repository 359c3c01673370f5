// Text-log plumbing shared by the replay readers: a buffered line reader that streams a file (or an
// in-memory string, for tests) line by line with 1-based line numbers, field splitting without
// allocation, std::from_chars number parsing, and the collector of log problems.
//
// Log problems (a malformed line, a duplicate or backwards timestamp, a gap) never stop a replay:
// each one is recorded with its file and line, counted per kind, and the first few are kept in full
// for the printed summary and summary.json.
#pragma once

#include <array>
#include <charconv>
#include <cstddef>
#include <cstdio>
#include <map>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

namespace replay {

struct LogIssue {
  std::string file;
  std::size_t line = 0;  // 1-based; 0 when the problem is not tied to one line
  std::string kind;      // "malformed", "duplicate_time", "backwards_time", "gap", ...
  std::string message;
};

class LogIssues {
 public:
  explicit LogIssues(std::size_t keep_first = 20) : keep_first_(keep_first) {}
  void add(const std::string& file, std::size_t line, std::string kind, std::string message);
  std::size_t count() const { return total_; }
  std::size_t count(const std::string& kind) const;
  const std::map<std::string, std::size_t>& countsByKind() const { return by_kind_; }
  const std::vector<LogIssue>& first() const { return first_; }  // the first keep_first issues
  // "N log problems (kind: n, ...); first: FILE:LINE: message; ..." or "no log problems".
  std::string summary(std::size_t show = 5) const;

 private:
  std::size_t keep_first_;
  std::size_t total_ = 0;
  std::map<std::string, std::size_t> by_kind_;
  std::vector<LogIssue> first_;
};

// Streams lines from a file in large blocks (no per-line allocation; a line view stays valid until
// the next call). Throws std::runtime_error naming the file if it cannot be opened or read.
class LineReader {
 public:
  explicit LineReader(const std::string& path);
  // Reads from `text` instead of a file; `name` stands for the file in messages.
  LineReader(std::string text, std::string name);
  LineReader(const LineReader&) = delete;
  LineReader& operator=(const LineReader&) = delete;
  LineReader(LineReader&& o) noexcept;
  LineReader& operator=(LineReader&& o) noexcept;
  ~LineReader();

  // The next line without its end-of-line characters ("\n" or "\r\n"); false at the end.
  bool next(std::string_view& line);
  std::size_t lineNumber() const { return line_no_; }  // of the line last returned
  const std::string& name() const { return name_; }

 private:
  bool refill();
  std::string name_;
  std::FILE* fp_ = nullptr;
  std::vector<char> buf_;
  std::size_t begin_ = 0, end_ = 0;  // unread bytes are buf_[begin_, end_)
  bool eof_ = false;
  std::size_t line_no_ = 0;
};

// Up to kMaxFields fields of a line. Whitespace mode splits on runs of blanks and tabs; a delimiter
// mode splits on each delimiter (fields are trimmed of blanks). Returns the number of fields, or
// kMaxFields + 1 when there were more (the extra ones are not stored).
inline constexpr std::size_t kMaxFields = 40;
using Fields = std::array<std::string_view, kMaxFields>;
std::size_t splitFields(std::string_view line, char delimiter, bool whitespace, Fields& out);

// Parses the whole of `s` (no surrounding blanks) as a finite double; false otherwise.
inline bool parseDouble(std::string_view s, double& v) {
  if (!s.empty() && s.front() == '+') s.remove_prefix(1);
  const char* const end = s.data() + s.size();
  const auto r = std::from_chars(s.data(), end, v);
  return r.ec == std::errc() && r.ptr == end && v - v == 0.0;
}

inline bool parseInt(std::string_view s, long& v) {
  if (!s.empty() && s.front() == '+') s.remove_prefix(1);
  const char* const end = s.data() + s.size();
  const auto r = std::from_chars(s.data(), end, v);
  return r.ec == std::errc() && r.ptr == end;
}

// Blank, or a comment starting with one of `comment_chars` after optional blanks.
bool isBlankOrComment(std::string_view line, std::string_view comment_chars);

}  // namespace replay
