// Fault injection for the crash, resume and interrupt tests. When the environment variable
// PCID_CRASH_AT names a point ("fit:3" after the third network is stored, "prepare", "fit",
// "score", "metrics" or "intervals" inside that stage's open transaction), the process sends itself
// a signal the moment it reaches it: SIGKILL by default, as the OOM killer or a power cut would,
// or the one PCID_CRASH_SIGNAL names ("INT", "TERM"), as a user's Ctrl-C would. Unset (always,
// outside those tests), a crash point does nothing.
#pragma once

#include <string_view>

namespace pcid::eval {

void CrashPoint(std::string_view name);

}  // namespace pcid::eval
