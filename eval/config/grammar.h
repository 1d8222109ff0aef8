// The small text grammars of pcid's inputs, each written once and used by the command line, sweep
// and hypotheses files, and the Python module alike. Every parser throws ConfigError naming
// `where` and quoting the text it could not read.
#pragma once

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace pcid::eval {

// The most seeds one seed list may name (a list is expanded into that many runs).
inline constexpr std::uint64_t kMaxSeedsPerList = 10000;

// A seed list: comma-separated items, each a whole number S or an inclusive range A..B (A <= B),
// e.g. "0..4", "7", "0,3,10..12". Seeds keep their order of appearance; a repeated seed is an
// error, and so is a list of more than kMaxSeedsPerList seeds.
std::vector<std::uint64_t> ParseSeedList(const std::string& text, const std::string& where);

// A task list over tasks [0, count): comma-separated items, each an index I or a range I-J,
// e.g. "3,5-7". Returned sorted, without repeats.
std::vector<int> ParseTaskList(const std::string& text, int count);

// A comma-separated list of names, e.g. "text,scales"; empty text is the empty list. Items are
// kept as written; an empty item ("a,,b") is an error.
std::vector<std::string> ParseNameList(const std::string& text, const std::string& where);

// One override as written on a command line: "key=value", the key dotted ("protocol.rho") and
// the value TOML text ("3", "[1.0, 2.0]", "\"rerun\""). Returns (key, value text); the value is
// checked later, by ApplyOverrides, as in a file.
std::pair<std::string, std::string> ParseOverride(const std::string& text,
                                                  const std::string& where);

}  // namespace pcid::eval
