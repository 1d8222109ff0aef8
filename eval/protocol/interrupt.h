// Ctrl-C and SIGTERM during a run: the first signal asks the run to stop at the next safe point
// (between fit iterations, scoring chunks and stages); the run is then marked 'failed' with the
// reason, so an interrupted run never looks complete. A second signal ends the process at once.
#pragma once

#include <stdexcept>

namespace pcid::eval {

class Interruption : public std::runtime_error {
 public:
  Interruption() : std::runtime_error("interrupted by signal") {}
};

// Installs the SIGINT / SIGTERM handlers (the CLI does this; library users need not).
void InstallInterruptHandler();
bool Interrupted();
// Throws Interruption once a signal has arrived.
void ThrowIfInterrupted();
// For tests: raise or clear the flag as a signal would.
void SetInterrupted(bool value);

}  // namespace pcid::eval
