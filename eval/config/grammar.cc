#include "eval/config/grammar.h"

#include <optional>
#include <set>
#include <sstream>

#include "eval/config/config.h"

namespace pcid::eval {
namespace {

// `text` as a whole number in [0, 2^64), or nullopt.
std::optional<std::uint64_t> WholeNumber(const std::string& text) {
  if (text.empty() || text.find_first_not_of("0123456789") != std::string::npos) return {};
  try {
    return std::stoull(text);
  } catch (const std::exception&) {
    return {};
  }
}

// The items of a comma-separated list, in order (an empty text has none).
std::vector<std::string> Items(const std::string& text) {
  std::vector<std::string> out;
  if (text.empty()) return out;
  std::istringstream in(text);
  for (std::string item; std::getline(in, item, ',');) out.push_back(item);
  if (text.back() == ',') out.push_back("");
  return out;
}

}  // namespace

std::vector<std::uint64_t> ParseSeedList(const std::string& text, const std::string& where) {
  const auto fail = [&](const std::string& why) -> void {
    throw ConfigError(where + ": seeds '" + text + "': " + why +
                      " (a seed list is S, A..B or a comma-separated list of them)");
  };
  std::vector<std::uint64_t> out;
  std::set<std::uint64_t> seen;
  for (const std::string& item : Items(text)) {
    const std::size_t dots = item.find("..");
    const std::optional<std::uint64_t> first = WholeNumber(item.substr(0, dots));
    const std::optional<std::uint64_t> last =
        dots == std::string::npos ? first : WholeNumber(item.substr(dots + 2));
    if (!first || !last) fail("'" + item + "' is not a whole number or a range A..B");
    if (*first > *last) fail("the range '" + item + "' runs backwards (A..B needs A <= B)");
    if (*last - *first >= kMaxSeedsPerList || out.size() + (*last - *first) >= kMaxSeedsPerList) {
      fail("more than " + std::to_string(kMaxSeedsPerList) + " seeds");
    }
    for (std::uint64_t s = *first;; ++s) {
      if (!seen.insert(s).second) fail("seed " + std::to_string(s) + " appears twice");
      out.push_back(s);
      if (s == *last) break;
    }
  }
  if (out.empty()) fail("no seed");
  return out;
}

std::vector<int> ParseTaskList(const std::string& text, int count) {
  std::set<int> out;
  const auto index = [&](const std::string& s) {
    const std::optional<std::uint64_t> v = WholeNumber(s);
    if (!v || *v >= static_cast<std::uint64_t>(count)) {
      throw ConfigError("task list '" + text + "': '" + s + "' is not a task index in [0, " +
                        std::to_string(count) + ")");
    }
    return static_cast<int>(*v);
  };
  for (const std::string& item : Items(text)) {
    const std::size_t dash = item.find('-', 1);
    const int first = index(item.substr(0, dash));
    const int last = dash == std::string::npos ? first : index(item.substr(dash + 1));
    for (int i = first; i <= last; ++i) out.insert(i);
  }
  if (out.empty()) throw ConfigError("task list '" + text + "' names no task");
  return {out.begin(), out.end()};
}

std::vector<std::string> ParseNameList(const std::string& text, const std::string& where) {
  std::vector<std::string> out = Items(text);
  for (const std::string& item : out) {
    if (item.empty()) throw ConfigError(where + ": '" + text + "' has an empty name");
  }
  return out;
}

std::pair<std::string, std::string> ParseOverride(const std::string& text,
                                                  const std::string& where) {
  const std::size_t eq = text.find('=');
  if (eq == std::string::npos || eq == 0 || eq + 1 == text.size()) {
    throw ConfigError(where + ": override '" + text +
                      "' is not key=value (e.g. protocol.rho=[0.5, 1.0] or seed=3)");
  }
  const auto trim = [](std::string s) {
    const std::size_t a = s.find_first_not_of(" \t"), b = s.find_last_not_of(" \t");
    return a == std::string::npos ? std::string() : s.substr(a, b - a + 1);
  };
  return {trim(text.substr(0, eq)), trim(text.substr(eq + 1))};
}

}  // namespace pcid::eval
