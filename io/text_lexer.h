// A line-aware tokenizer for the text mesh formats: numbers parse with std::from_chars, and every
// error can name the line it came from.
#pragma once

#include <charconv>
#include <cstdint>
#include <string>
#include <string_view>

namespace prt {

class TextLexer {
 public:
  explicit TextLexer(std::string_view text) : text_(text) {}

  // Advances to the next non-empty line (comments from `comment` on are dropped); false at the end.
  bool NextLine(char comment = '#') {
    while (pos_ < text_.size()) {
      const size_t end = text_.find('\n', pos_);
      const size_t stop = end == std::string_view::npos ? text_.size() : end;
      line_ = text_.substr(pos_, stop - pos_);
      pos_ = stop + 1;
      ++line_number_;
      if (const size_t c = line_.find(comment); c != std::string_view::npos) line_ = line_.substr(0, c);
      SkipSpace();
      if (!line_.empty()) return true;
    }
    return false;
  }

  // The next whitespace-separated token of the current line, empty at its end.
  std::string_view Token() {
    SkipSpace();
    size_t n = 0;
    while (n < line_.size() && !IsSpace(line_[n])) ++n;
    std::string_view token = line_.substr(0, n);
    line_ = line_.substr(n);
    return token;
  }
  bool AtLineEnd() {
    SkipSpace();
    return line_.empty();
  }
  std::string_view Rest() {
    SkipSpace();
    std::string_view rest = line_;
    while (!rest.empty() && IsSpace(rest.back())) rest.remove_suffix(1);
    line_ = {};
    return rest;
  }
  size_t line_number() const { return line_number_; }

  static bool ParseDouble(std::string_view token, double& value) {
    if (!token.empty() && token[0] == '+') token.remove_prefix(1);
    const auto [end, ec] = std::from_chars(token.data(), token.data() + token.size(), value);
    return ec == std::errc() && end == token.data() + token.size();
  }
  static bool ParseInt(std::string_view token, int64_t& value) {
    if (!token.empty() && token[0] == '+') token.remove_prefix(1);
    const auto [end, ec] = std::from_chars(token.data(), token.data() + token.size(), value);
    return ec == std::errc() && end == token.data() + token.size();
  }

 private:
  static bool IsSpace(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f'; }
  void SkipSpace() {
    size_t n = 0;
    while (n < line_.size() && IsSpace(line_[n])) ++n;
    line_ = line_.substr(n);
  }
  std::string_view text_;
  std::string_view line_;
  size_t pos_ = 0;
  size_t line_number_ = 0;
};

// "file:line: message"
inline std::string AtLine(const std::string& path, size_t line, const std::string& message) {
  return path + ":" + std::to_string(line) + ": " + message;
}

}  // namespace prt
