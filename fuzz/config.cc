// Fuzz target for the TOML run configuration (eval/config/config.h).
//
// Input: TOML text, parsed with ParseConfig. A configuration that parses is written back with
// ToToml and parsed again, and must come back equal (config.h promises
// ParseConfig(ToToml(c)) == c for every valid c).
//
// Normal outcomes: a Config, or ConfigError. Anything else (another exception type, a crash, a
// sanitizer report, a failed round trip) is a finding. toml++ is Debian's shared library, so the
// fuzzer sees coverage only in pcid's code, not inside the TOML parser.
#include "eval/config/config.h"

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  pcid::eval::Config config;
  try {
    config = pcid::eval::ParseConfig(text, "fuzz.toml");
  } catch (const pcid::eval::ConfigError&) {
    return 0;
  }
  const std::string written = pcid::eval::ToToml(config);
  pcid::eval::Config again;
  try {
    again = pcid::eval::ParseConfig(written, "fuzz-roundtrip.toml");
  } catch (const pcid::eval::ConfigError& e) {
    std::fprintf(stderr, "ToToml output does not parse: %s\n%s", e.what(), written.c_str());
    std::abort();
  }
  if (!(again == config)) {
    std::fprintf(stderr, "ToToml round trip changed the config:\n%s", written.c_str());
    std::abort();
  }
  return 0;
}
