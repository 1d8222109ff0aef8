#include "eval/protocol/crash_point.h"

#include <csignal>
#include <cstdlib>
#include <string>

namespace pcid::eval {
namespace {

int CrashSignal() {
  const char* name = std::getenv("PCID_CRASH_SIGNAL");
  const std::string s = name ? name : "KILL";
  if (s == "INT") return SIGINT;
  if (s == "TERM") return SIGTERM;
  return SIGKILL;
}

}  // namespace

void CrashPoint(std::string_view name) {
  static const char* const target = std::getenv("PCID_CRASH_AT");
  if (target && name == target) std::raise(CrashSignal());
}

}  // namespace pcid::eval
