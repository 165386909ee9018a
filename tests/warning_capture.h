// Captures fdof::warn for the lifetime of a test, for tests that expect (or forbid) warnings.
#pragma once
#include <string>
#include <vector>

#include "core/error.h"

namespace fdof::testing {

inline std::vector<std::string>& captured_warnings() {
  static std::vector<std::string> warnings;
  return warnings;
}
inline void collect_warning(const std::string& message) { captured_warnings().push_back(message); }

struct WarningCapture {
  WarningCapture() {
    captured_warnings().clear();
    set_warning_sink(&collect_warning);
  }
  ~WarningCapture() { set_warning_sink(nullptr); }
  size_t count_containing(const std::string& text) const {
    size_t n = 0;
    for (const std::string& w : captured_warnings()) n += w.find(text) != std::string::npos;
    return n;
  }
  std::string all() const {
    std::string s;
    for (const std::string& w : captured_warnings()) s += w + "\n";
    return s;
  }
};

}  // namespace fdof::testing
