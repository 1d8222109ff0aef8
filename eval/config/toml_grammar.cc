#include "eval/config/toml_grammar.h"

#include <optional>

#include "eval/config/config.h"
#include "eval/config/grammar.h"

namespace pcid::eval {

std::vector<std::uint64_t> TomlSeedList(const toml::node& node, const std::string& where) {
  if (const std::optional<std::string> text = node.value<std::string>()) {
    return ParseSeedList(*text, where);
  }
  const toml::array* array = node.as_array();
  if (!array) throw ConfigError(where + ": expected a seed list (\"0..4\") or an array of seeds");
  std::string text;
  for (const toml::node& item : *array) {
    const std::optional<std::int64_t> seed = item.value_exact<std::int64_t>();
    if (!seed || *seed < 0) {
      throw ConfigError(where + ": every seed of the array must be a non-negative integer");
    }
    if (!text.empty()) text += ',';
    text += std::to_string(*seed);
  }
  return ParseSeedList(text, where);
}

}  // namespace pcid::eval
