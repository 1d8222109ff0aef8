// The grammars of eval/config/grammar.h read from TOML values, for the files that hold them
// (sweep files, replication hypotheses). Only code that already parses TOML includes this.
#pragma once

#include <toml++/toml.h>

#include <cstdint>
#include <string>
#include <vector>

namespace pcid::eval {

// A seed list written as text ("0..4", "0,3,5..7") or as an array of non-negative integers
// ([0, 1, 2]); both are read by ParseSeedList, so both have its rules and limit.
std::vector<std::uint64_t> TomlSeedList(const toml::node& node, const std::string& where);

}  // namespace pcid::eval
