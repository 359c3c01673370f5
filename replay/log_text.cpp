#include "replay/log_text.hpp"

#include <algorithm>

#include <cerrno>
#include <cstring>
#include <stdexcept>

namespace replay {

void LogIssues::add(const std::string& file, std::size_t line, std::string kind, std::string message) {
  ++total_;
  ++by_kind_[kind];
  // In file and line order, though a reader that looks one line ahead may report a later line
  // first; a full list keeps the earliest lines.
  LogIssue issue{file, line, std::move(kind), std::move(message)};
  const auto pos = std::upper_bound(first_.begin(), first_.end(), issue, [](const LogIssue& a, const LogIssue& b) {
    return a.file == b.file ? a.line < b.line : false;
  });
  if (first_.size() < keep_first_) {
    first_.insert(pos, std::move(issue));
  } else if (pos != first_.end()) {
    first_.insert(pos, std::move(issue));
    first_.pop_back();
  }
}

std::size_t LogIssues::count(const std::string& kind) const {
  const auto it = by_kind_.find(kind);
  return it == by_kind_.end() ? 0 : it->second;
}

std::string LogIssues::summary(std::size_t show) const {
  if (total_ == 0) return "no log problems";
  std::string s = std::to_string(total_) + " log problem" + (total_ == 1 ? "" : "s") + " (";
  bool first_kind = true;
  for (const auto& [k, n] : by_kind_) {
    s += (first_kind ? "" : ", ") + k + ": " + std::to_string(n);
    first_kind = false;
  }
  s += ")";
  for (std::size_t i = 0; i < first_.size() && i < show; ++i) {
    const LogIssue& e = first_[i];
    s += "\n  " + e.file + ":" + std::to_string(e.line) + ": " + e.message;
  }
  if (total_ > show && first_.size() >= show) s += "\n  ...";
  return s;
}

namespace {
constexpr std::size_t kBlock = 1 << 20;  // 1 MiB reads: the per-call cost vanishes against parsing
}

LineReader::LineReader(const std::string& path) : name_(path) {
  fp_ = std::fopen(path.c_str(), "rb");
  if (!fp_) throw std::runtime_error(path + ": cannot open: " + std::strerror(errno));
  buf_.resize(kBlock);
}

LineReader::LineReader(std::string text, std::string name) : name_(std::move(name)) {
  buf_.assign(text.begin(), text.end());
  end_ = buf_.size();
  eof_ = true;
}

LineReader::LineReader(LineReader&& o) noexcept { *this = std::move(o); }

LineReader& LineReader::operator=(LineReader&& o) noexcept {
  if (this != &o) {
    if (fp_) std::fclose(fp_);
    name_ = std::move(o.name_);
    fp_ = o.fp_;
    o.fp_ = nullptr;  // the moved-from reader must not close the file
    buf_ = std::move(o.buf_);
    begin_ = o.begin_;
    end_ = o.end_;
    eof_ = o.eof_;
    line_no_ = o.line_no_;
  }
  return *this;
}

LineReader::~LineReader() {
  if (fp_) std::fclose(fp_);
}

bool LineReader::refill() {
  if (eof_) return false;
  // Move the unread tail to the front; grow when a single line fills the buffer.
  const std::size_t tail = end_ - begin_;
  if (begin_ > 0 && tail > 0) std::memmove(buf_.data(), buf_.data() + begin_, tail);
  begin_ = 0;
  end_ = tail;
  if (end_ == buf_.size()) buf_.resize(buf_.size() * 2);
  const std::size_t got = std::fread(buf_.data() + end_, 1, buf_.size() - end_, fp_);
  if (got == 0) {
    if (std::ferror(fp_)) throw std::runtime_error(name_ + ": read error: " + std::strerror(errno));
    eof_ = true;
    return false;
  }
  end_ += got;
  return true;
}

bool LineReader::next(std::string_view& line) {
  for (;;) {
    const char* const base = buf_.data();
    const void* nl = begin_ < end_ ? std::memchr(base + begin_, '\n', end_ - begin_) : nullptr;
    if (nl) {
      const std::size_t pos = static_cast<std::size_t>(static_cast<const char*>(nl) - base);
      std::size_t len = pos - begin_;
      if (len > 0 && base[begin_ + len - 1] == '\r') --len;
      line = std::string_view(base + begin_, len);
      begin_ = pos + 1;
      ++line_no_;
      return true;
    }
    if (!refill()) {
      if (begin_ >= end_) return false;
      // Last line without a newline.
      const char* const data = buf_.data();  // refill() may have grown the buffer
      std::size_t len = end_ - begin_;
      if (data[begin_ + len - 1] == '\r') --len;
      line = std::string_view(buf_.data() + begin_, len);
      begin_ = end_;
      ++line_no_;
      return true;
    }
  }
}

namespace {
inline bool isBlank(char c) { return c == ' ' || c == '\t'; }
inline std::string_view trim(std::string_view s) {
  while (!s.empty() && isBlank(s.front())) s.remove_prefix(1);
  while (!s.empty() && isBlank(s.back())) s.remove_suffix(1);
  return s;
}
}  // namespace

std::size_t splitFields(std::string_view line, char delimiter, bool whitespace, Fields& out) {
  std::size_t n = 0;
  const std::size_t len = line.size();
  std::size_t i = 0;
  if (whitespace) {
    while (i < len) {
      while (i < len && isBlank(line[i])) ++i;
      if (i >= len) break;
      const std::size_t b = i;
      while (i < len && !isBlank(line[i])) ++i;
      if (n == kMaxFields) return kMaxFields + 1;
      out[n++] = line.substr(b, i - b);
    }
    return n;
  }
  std::size_t b = 0;
  for (i = 0; i <= len; ++i) {
    if (i == len || line[i] == delimiter) {
      if (n == kMaxFields) return kMaxFields + 1;
      out[n++] = trim(line.substr(b, i - b));
      b = i + 1;
    }
  }
  return n;
}

bool isBlankOrComment(std::string_view line, std::string_view comment_chars) {
  const std::string_view t = trim(line);
  return t.empty() || comment_chars.find(t.front()) != std::string_view::npos;
}

}  // namespace replay
