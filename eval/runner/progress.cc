#include "eval/runner/progress.h"

#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <iostream>
#include <memory>
#include <mutex>
#include <ostream>
#include <string>
#include <vector>

namespace pcid::eval {
namespace {

// Without a terminal, a stage still running writes a line of its count at most this often.
constexpr double kPlainProgressSeconds = 15.0;

// Fit progress: on a terminal, one line per fit updated in place (cursor movement); otherwise a
// plain line when each fit finishes.
class FitBoard : public FitProgress {
 public:
  FitBoard(std::ostream& out, bool tty) : out_(out), tty_(tty) {}
  void Start(int slot, const std::string& name) override {
    std::lock_guard<std::mutex> lock(mu_);
    if (static_cast<int>(names_.size()) <= slot) {
      names_.resize(static_cast<std::size_t>(slot) + 1);
      row_.resize(static_cast<std::size_t>(slot) + 1, -1);
    }
    names_[static_cast<std::size_t>(slot)] = name;
    if (tty_) {
      row_[static_cast<std::size_t>(slot)] = lines_++;
      out_ << "  fit " << name << ": starting\n" << std::flush;
    }
  }
  void Iteration(int slot, int iteration, double cost) override {
    if (!tty_) return;
    std::lock_guard<std::mutex> lock(mu_);
    char buf[160];
    std::snprintf(buf, sizeof buf, "  fit %s: iteration %d, cost %.6g",
                  names_[static_cast<std::size_t>(slot)].c_str(), iteration, cost);
    Rewrite(slot, buf);
  }
  void Finish(int slot, const FitRecord& r) override {
    std::lock_guard<std::mutex> lock(mu_);
    char buf[200];
    std::snprintf(buf, sizeof buf, "  fit %s: %s, %d iterations, cost %.6g -> %.6g, %.1f s",
                  names_[static_cast<std::size_t>(slot)].c_str(), r.summary.termination.c_str(),
                  r.summary.iterations, r.summary.initial_cost, r.summary.final_cost,
                  r.summary.seconds);
    if (tty_) {
      Rewrite(slot, buf);
    } else {
      out_ << buf << "\n" << std::flush;
    }
  }

 private:
  void Rewrite(int slot, const char* text) {
    const int up = lines_ - row_[static_cast<std::size_t>(slot)];
    out_ << "\033[" << up << "A\r\033[2K" << text << "\033[" << up << "B\r" << std::flush;
  }
  std::ostream& out_;
  bool tty_;
  std::mutex mu_;
  std::vector<std::string> names_;
  std::vector<int> row_;
  int lines_ = 0;
};

}  // namespace

std::unique_ptr<FitProgress> MakeFitBoard(std::ostream& out, bool tty) {
  return std::make_unique<FitBoard>(out, tty);
}

ProgressFn StageProgress(std::ostream& log, bool tty) {
  const auto t0 = std::chrono::steady_clock::now();
  auto last_line = std::make_shared<double>(0.0);  // when the last plain line was written, s
  return [&log, tty, t0, last_line](const std::string& stage, std::int64_t done,
                                    std::int64_t total) {
    const double secs =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    char buf[200];
    if (tty) {
      std::snprintf(buf, sizeof buf, "\r  %s: %lld/%lld  (%.1f s)%s", stage.c_str(),
                    static_cast<long long>(done), static_cast<long long>(total), secs,
                    done == total ? "\n" : "");
      log << buf << std::flush;
    } else if (done == total) {
      std::snprintf(buf, sizeof buf, "  %s: done (%.1f s)\n", stage.c_str(), secs);
      log << buf << std::flush;
      *last_line = secs;
    } else if (done > 0 && secs - *last_line >= kPlainProgressSeconds) {  // a long stage, logged
      std::snprintf(buf, sizeof buf, "  %s: %lld/%lld (%.1f s)\n", stage.c_str(),
                    static_cast<long long>(done), static_cast<long long>(total), secs);
      log << buf << std::flush;
      *last_line = secs;
    }
  };
}

bool IsTerminal(const std::ostream& log) { return isatty(fileno(stderr)) && &log == &std::clog; }

}  // namespace pcid::eval
