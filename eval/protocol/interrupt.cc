#include "eval/protocol/interrupt.h"

#include <atomic>
#include <csignal>

namespace pcid::eval {
namespace {

std::atomic<bool> g_interrupted{false};
static_assert(std::atomic<bool>::is_always_lock_free, "the signal handler needs a lock-free flag");

extern "C" void OnSignal(int) { g_interrupted.store(true); }

}  // namespace

void InstallInterruptHandler() {
  struct sigaction sa {};
  sa.sa_handler = OnSignal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = SA_RESETHAND;  // the second signal takes the default action
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
}

bool Interrupted() { return g_interrupted.load(); }

void ThrowIfInterrupted() {
  if (g_interrupted.load()) throw Interruption();
}

void SetInterrupted(bool value) { g_interrupted.store(value); }

}  // namespace pcid::eval
