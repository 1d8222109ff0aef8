// Scores of a monitor of your own, brought into a run so that they are evaluated exactly as
// pcid's channels are: the same windows, metrics (AUC, AP, operating points; pooled, per family,
// per cell), cluster-bootstrap, BCa and DeLong intervals with the run's replicates and seed,
// paired differences against every score channel of the run, and a tau calibrated on the
// channel's calibration-window scores as the paper's trigger is (tau = s_(k), k = 1 +
// ceil(level (B - 1)), with the run's k and B).
//
// The score file is CSV with the header `window_id,score` and one line per scored window of the
// run (`pcid export` lists them, calibration windows included). It is checked whole before
// anything is written, and the import is one transaction: a refused file leaves the database as
// it was, byte for byte.
#pragma once

#include <cstdint>
#include <iosfwd>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace pcid::eval {

// Which values the file marks anomalous. The scores table holds every channel oriented so that
// higher is anomalous: a 'lower' channel's values are stored negated, and the catalogue says so.
enum class Direction { kHigher, kLower };
const char* DirectionToString(Direction d);  // "higher" | "lower"
bool StringToDirection(const std::string& text, Direction* d);

// A refused score file: the message names the file, the line where there is one, and the
// problem.
class ImportError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct ImportOptions {
  std::string db;
  std::int64_t run_id = 0;  // 0: the latest complete run
  std::string channel;      // the new channel's name: letters, digits, '_' and '.'
  std::string file;         // CSV window_id,score
  Direction direction = Direction::kHigher;
  std::string description;  // one line: what the score is (stored as the channel's definition)
};

// The (window_id, score) lines of a score file, in file order, with their line numbers.
struct ScoreLine {
  std::int64_t window_id = 0;
  double score = 0.0;
  std::size_t line = 0;
};
// Reads and checks the file's form: the header, two fields per line, an integer id, a finite
// number. ImportError otherwise.
std::vector<ScoreLine> ReadScoreCsv(const std::string& path);
// The same from the file's text; `path` names it in errors.
std::vector<ScoreLine> ParseScoreCsv(const std::string& text, const std::string& path);
// The scores in the order of `scored` (the run's scored window ids, ascending): each window
// exactly once, no other id. ImportError naming the line of a duplicate or unknown id, or the
// missing windows.
std::vector<double> MatchWindows(const std::vector<ScoreLine>& lines,
                                 const std::vector<std::int64_t>& scored, const std::string& path);

struct ImportResult {
  std::int64_t run_id = 0;
  std::size_t windows = 0;
  std::string sha256;
  double tau = 0.0;
  double seconds_read = 0.0, seconds_metrics = 0.0;  // reading + checking; metrics + intervals
};

// Imports the file as channel `options.channel` of the run and writes its metrics, intervals,
// paired differences and tau. ImportError for a refused file or name; std::runtime_error for a
// missing database or run. Progress lines go to `log`.
ImportResult ImportScores(const ImportOptions& options, std::ostream& log);

}  // namespace pcid::eval
