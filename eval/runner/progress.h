// Progress of a run on a log stream: each fit's iterations, and each stage's count of done
// items. On a terminal the lines are updated in place; otherwise one plain line is written when
// a fit or a stage finishes, so logs stay readable.
#pragma once

#include <iosfwd>
#include <memory>

#include "eval/protocol/run.h"
#include "eval/protocol/training.h"

namespace pcid::eval {

// Whether `log` is std::clog writing to a terminal.
bool IsTerminal(const std::ostream& log);

// A FitProgress writing to `out`; with `tty`, one line per fit updated in place.
std::unique_ptr<FitProgress> MakeFitBoard(std::ostream& out, bool tty);

// Stage progress lines on `log`, timed from the call.
ProgressFn StageProgress(std::ostream& log, bool tty);

}  // namespace pcid::eval
