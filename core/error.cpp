#include "core/error.h"

#include <atomic>
#include <cstdio>

namespace fdof {
namespace {
std::atomic<WarningSink> g_sink{nullptr};
}

void warn(const std::string& message) {
  if (auto sink = g_sink.load()) {
    sink(message);
  } else {
    std::fprintf(stderr, "fdof: warning: %s\n", message.c_str());
  }
}

void set_warning_sink(WarningSink sink) { g_sink.store(sink); }

}  // namespace fdof
