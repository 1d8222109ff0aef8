#include "eval/runner/sweep.h"

#include <toml++/toml.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <ostream>
#include <set>
#include <sstream>

#include "eval/config/grammar.h"
#include "eval/config/toml_grammar.h"
#include "eval/runner/replicate.h"
#include "eval/runner/run_lifecycle.h"

namespace pcid::eval {
namespace {

namespace fs = std::filesystem;

[[noreturn]] void Fail(const std::string& where, const std::string& what) {
  throw ConfigError(where + ": " + what);
}

// One value of an axis: the overrides it applies and what it adds to the label.
struct Choice {
  std::string part;  // label part ("" for none)
  ConfigOverrides overrides;
  std::string config;                // a base config file for its runs ("" = the sweep's)
  std::vector<std::uint64_t> seeds;  // its own seeds (empty = the sweep's)
};

struct Axis {
  std::string name;
  std::vector<Choice> choices;
  bool always_labels = false;  // variants name their runs even when there is one
};

// A parsed sweep file before expansion.
struct SweepSpec {
  std::string path, dir, label, base_name;
  Config base;
  std::vector<std::uint64_t> seeds;
  std::vector<Axis> axes;
};

// ---- TOML values ----------------------------------------------------------------------------

// A value as the TOML text an override takes ("3", "[1.0, 2.0]", "\"text\"").
std::string ValueText(const toml::node& node, const std::string& where) {
  std::ostringstream text;
  if (const toml::array* a = node.as_array()) {
    text << *a;
    return text.str();
  }
  if (node.is_table()) Fail(where, "a table is not a config value");
  text << toml::table{{"v", node}};  // "v = <value>"
  const std::string s = text.str();
  return s.substr(s.find('=') + 2);
}

std::string Quoted(const std::string& s) { return ValueText(toml::value<std::string>(s), ""); }

void RejectUnknown(const toml::table& t, const std::set<std::string>& known,
                   const std::string& where) {
  for (const auto& [key, value] : t) {
    if (!known.count(std::string(key.str()))) Fail(where, std::string(key.str()) + ": unknown key");
  }
}

std::string String(const toml::table& t, const std::string& key, const std::string& where) {
  const toml::node* n = t.get(key);
  if (!n) return "";
  const std::optional<std::string> v = n->value<std::string>();
  if (!v) Fail(where, key + ": expected a string");
  return *v;
}

std::vector<std::string> Strings(const toml::node& node, const std::string& where) {
  const toml::array* arr = node.as_array();
  if (!arr || arr->empty()) Fail(where, "expected a non-empty array of strings");
  std::vector<std::string> out;
  for (const toml::node& n : *arr) {
    const std::optional<std::string> v = n.value<std::string>();
    if (!v) Fail(where, "expected a non-empty array of strings");
    out.push_back(*v);
  }
  return out;
}

std::string Absolute(const std::string& dir, const std::string& path) {
  const fs::path p(path);
  return (p.is_absolute() ? p : fs::absolute(fs::path(dir) / p)).lexically_normal().string();
}

ConfigOverrides OverridesOf(const toml::node* node, const std::string& where) {
  ConfigOverrides out;
  if (!node) return out;
  const toml::table* t = node->as_table();
  if (!t) Fail(where, "overrides: expected a table of dotted keys");
  for (const auto& [key, value] : *t) {
    out.emplace_back(std::string(key.str()), ValueText(value, where + ": " + std::string(key)));
  }
  return out;
}

// ---- axes -----------------------------------------------------------------------------------

Axis DataAxis(const toml::node& node, const SweepSpec& spec) {
  Axis axis{"data", {}};
  for (const std::string& d : Strings(node, spec.path + ": data")) {
    if (d == "simulator" || d.empty()) {
      axis.choices.push_back({"simulator", {{"data.path", Quoted("")}}, "", {}});
    } else {
      const std::string path = Absolute(spec.dir, d);
      axis.choices.push_back(
          {fs::path(path).filename().string(), {{"data.path", Quoted(path)}}, "", {}});
    }
  }
  return axis;
}

Axis ProtocolAxis(const toml::node& node, const SweepSpec& spec) {
  Axis axis{"protocol", {}};
  for (const std::string& p : Strings(node, spec.path + ": protocol")) {
    axis.choices.push_back({p, {{"protocol.name", Quoted(p)}}, "", {}});
  }
  return axis;
}

Axis KeyAxis(const toml::table& t, const std::string& where) {
  RejectUnknown(t, {"key", "values", "name"}, where);
  const std::string key = String(t, "key", where);
  const toml::array* values = t["values"].as_array();
  if (!values || values->empty()) Fail(where, "values: expected a non-empty array");
  const std::string name = t.contains("name") ? String(t, "name", where) : key;
  Axis axis{name, {}};
  for (const toml::node& v : *values) {
    const std::string text = ValueText(v, where + ": values");
    axis.choices.push_back({name + "=" + text, {{key, text}}, "", {}});
  }
  return axis;
}

Choice ReadVariant(const toml::table& v, const std::string& where, const std::string& dir) {
  RejectUnknown(v, {"name", "description", "overrides", "config", "seeds"}, where);
  Choice c;
  c.part = String(v, "name", where);
  if (c.part.empty()) Fail(where, "every variant needs a name");
  const std::string w = where + ": variant " + c.part;
  c.overrides = OverridesOf(v.get("overrides"), w);
  if (v.contains("config")) c.config = Absolute(dir, String(v, "config", w));
  if (const toml::node* s = v.get("seeds")) c.seeds = TomlSeedList(*s, w);
  return c;
}

Axis VariantsAxis(const toml::table& t, const std::string& where, const std::string& dir) {
  RejectUnknown(t, {"name", "variants"}, where);
  Axis axis{String(t, "name", where), {}, true};
  if (axis.name.empty()) axis.name = "variant";
  const toml::array* list = t["variants"].as_array();
  if (!list || list->empty()) Fail(where, "variants: expected a non-empty array of tables");
  for (const toml::node& n : *list) {
    if (!n.is_table()) Fail(where, "variants: expected tables");
    axis.choices.push_back(ReadVariant(*n.as_table(), where, dir));
  }
  return axis;
}

Axis HypothesesAxis(const toml::table& t, const std::string& where, const SweepSpec& spec) {
  RejectUnknown(t, {"name", "hypotheses", "only"}, where);
  const std::string file = Absolute(spec.dir, String(t, "hypotheses", where));
  const ReplicationStudy study = LoadReplicationStudy(file, spec.base);
  std::set<std::string> only, unseen;
  if (const toml::node* o = t.get("only")) {
    for (const std::string& name : Strings(*o, where + ": only")) only.insert(name);
  }
  unseen = only;
  Axis axis{t.contains("name") ? String(t, "name", where) : "hypothesis", {}, true};
  for (const Hypothesis& h : study.hypotheses) {
    if (!only.empty() && !only.count(h.name)) continue;
    unseen.erase(h.name);
    axis.choices.push_back({h.name, h.overrides, h.config, h.seeds});
  }
  if (!unseen.empty()) Fail(where, "only: no hypothesis " + *unseen.begin() + " in " + file);
  return axis;
}

Axis ReadAxis(const toml::node& node, const std::string& where, const SweepSpec& spec) {
  const toml::table* t = node.as_table();
  if (!t) Fail(where, "[[axis]] entries must be tables");
  if (t->contains("key")) return KeyAxis(*t, where);
  if (t->contains("variants")) return VariantsAxis(*t, where, spec.dir);
  if (t->contains("hypotheses")) return HypothesesAxis(*t, where, spec);
  Fail(where, "an [[axis]] needs `key` and `values`, `variants`, or `hypotheses`");
}

// ---- the file -------------------------------------------------------------------------------

toml::table ParseRoot(const std::string& text, const std::string& path) {
  try {
    return toml::parse(text, path);
  } catch (const toml::parse_error& e) {
    std::ostringstream msg;
    msg << path << ":" << e.source().begin.line << ":" << e.source().begin.column << ": "
        << e.description();
    throw ConfigError(msg.str());
  }
}

void ReadBase(const toml::table& root, SweepSpec& spec) {
  const std::string config = String(root, "config", spec.path);
  const toml::node* inline_base = root.get("base");
  if (!config.empty() && inline_base) Fail(spec.path, "give `config` or [base], not both");
  if (!config.empty()) {
    spec.base_name = Absolute(spec.dir, config);
    spec.base = LoadConfigFile(spec.base_name);
  } else if (inline_base) {
    if (!inline_base->is_table()) Fail(spec.path, "base: expected a table [base]");
    std::ostringstream text;
    text << *inline_base->as_table();
    spec.base_name = "[base]";
    spec.base = ParseConfig(text.str(), spec.path + " [base]");
  } else {
    spec.base_name = "built-in";
    spec.base = DefaultConfig();
  }
}

SweepSpec ReadSpec(const toml::table& root, const std::string& path) {
  RejectUnknown(root, {"label", "config", "base", "seeds", "data", "protocol", "axis", "slurm"},
                path);
  SweepSpec spec;
  spec.path = path;
  spec.dir = fs::absolute(path).parent_path().string();
  spec.label = String(root, "label", path);
  ReadBase(root, spec);
  spec.seeds = root.contains("seeds") ? TomlSeedList(*root.get("seeds"), path)
                                      : std::vector<std::uint64_t>{spec.base.seed};
  if (const toml::node* d = root.get("data")) spec.axes.push_back(DataAxis(*d, spec));
  if (const toml::node* p = root.get("protocol")) spec.axes.push_back(ProtocolAxis(*p, spec));
  if (const toml::node* list = root.get("axis")) {
    const toml::array* arr = list->as_array();
    if (!arr) Fail(path, "axis: expected [[axis]] tables");
    for (std::size_t i = 0; i < arr->size(); ++i) {
      spec.axes.push_back(ReadAxis(*arr->get(i), path + ": axis " + std::to_string(i + 1), spec));
    }
  }
  return spec;
}

// ---- expansion ------------------------------------------------------------------------------

bool SetsKey(const ConfigOverrides& overrides, const std::string& key) {
  for (const auto& [k, v] : overrides) {
    if (k == key) return true;
  }
  return false;
}

// The runs of one combination of axis values (`pick`: one choice per axis), one per seed.
void AddRuns(const SweepSpec& spec, const std::vector<std::size_t>& pick, RunList& runs) {
  PlannedRun proto;
  std::vector<std::string> parts;
  std::vector<std::uint64_t> seeds = spec.seeds;
  std::string config_file;
  for (std::size_t a = 0; a < spec.axes.size(); ++a) {
    const Choice& c = spec.axes[a].choices[pick[a]];
    proto.overrides.insert(proto.overrides.end(), c.overrides.begin(), c.overrides.end());
    const Axis& axis = spec.axes[a];
    if (!c.part.empty() && (axis.always_labels || axis.choices.size() > 1)) parts.push_back(c.part);
    if (!c.seeds.empty()) seeds = c.seeds;
    if (!c.config.empty() && !config_file.empty()) {
      Fail(spec.path,
           "two axes give a run its base config (" + config_file + ", " + c.config + ")");
    }
    if (!c.config.empty()) config_file = c.config;
  }
  const std::string where = spec.path + ": run " + std::to_string(runs.size());
  const Config start = config_file.empty() ? spec.base : LoadConfigFile(config_file);
  proto.base = config_file.empty() ? spec.base_name : config_file;
  proto.config = ApplyOverrides(start, proto.overrides, where);
  if (!proto.config.data.empty()) proto.config.data = Absolute(".", proto.config.data);
  const std::string prefix = spec.label.empty() ? start.label : spec.label;
  if (!prefix.empty()) parts.insert(parts.begin(), prefix);
  std::string label = proto.config.label;
  if (!SetsKey(proto.overrides, "label")) {
    label.clear();
    for (const std::string& p : parts) label += (label.empty() ? "" : "/") + p;
  }
  for (std::uint64_t seed : seeds) {
    PlannedRun r = proto;
    r.name = (label.empty() ? "" : label + " ") + "seed " + std::to_string(seed);
    r.config.seed = seed;
    r.config.label = label;
    r.config.model_out = "";
    ValidateConfig(r.config, spec.path + ": run " + std::to_string(runs.size()));
    runs.push_back(std::move(r));
  }
}

RunList Expand(const SweepSpec& spec) {
  std::size_t total = 1;
  for (const Axis& a : spec.axes) total *= a.choices.size();
  RunList runs;
  std::vector<std::size_t> pick(spec.axes.size(), 0);
  for (std::size_t combo = 0; combo < total; ++combo) {
    std::size_t rest = combo;  // the last axis varies fastest
    for (std::size_t a = spec.axes.size(); a-- > 0;) {
      pick[a] = rest % spec.axes[a].choices.size();
      rest /= spec.axes[a].choices.size();
    }
    AddRuns(spec, pick, runs);
  }
  std::map<std::pair<std::string, std::uint64_t>, std::size_t> seen;
  for (std::size_t i = 0; i < runs.size(); ++i) {
    const Config& c = runs[i].config;
    const auto [it, fresh] = seen.emplace(std::make_pair(c.label, c.seed), i);
    if (!fresh) {
      Fail(spec.path, "runs " + std::to_string(it->second) + " and " + std::to_string(i) +
                          " have the same label '" + c.label + "' and seed " +
                          std::to_string(c.seed));
    }
  }
  return runs;
}

int IntKey(const toml::table& t, const std::string& key, int fallback, int min,
           const std::string& where) {
  const toml::node* n = t.get(key);
  if (!n) return fallback;
  const std::optional<std::int64_t> v = n->value<std::int64_t>();
  if (!v || *v < min || *v > 1000000) {
    Fail(where, key + ": expected an integer >= " + std::to_string(min));
  }
  return static_cast<int>(*v);
}

SlurmOptions ReadSlurm(const toml::table& t, const std::string& where) {
  RejectUnknown(t,
                {"job_name", "partition", "account", "qos", "time", "mem", "cpus_per_task",
                 "array_limit", "requeue", "scratch", "pcid", "extra"},
                where);
  SlurmOptions s;
  if (t.contains("job_name")) s.job_name = String(t, "job_name", where);
  s.partition = String(t, "partition", where);
  s.account = String(t, "account", where);
  s.qos = String(t, "qos", where);
  s.time = String(t, "time", where);
  s.mem = String(t, "mem", where);
  s.scratch = String(t, "scratch", where);
  s.pcid = String(t, "pcid", where);
  s.cpus_per_task = IntKey(t, "cpus_per_task", 1, 1, where);
  s.array_limit = IntKey(t, "array_limit", 0, 0, where);
  if (const toml::node* r = t.get("requeue")) {
    if (!r->is_boolean()) Fail(where, "requeue: expected true or false");
    s.requeue = *r->value<bool>();
  }
  if (const toml::node* e = t.get("extra")) s.extra = Strings(*e, where + ": extra");
  return s;
}

}  // namespace

SlurmOptions ParseSlurmOptions(const std::string& text, const std::string& where) {
  const toml::table root = ParseRoot(text, where);
  const toml::node* slurm = root.get("slurm");
  if (!slurm) return {};
  if (!slurm->is_table()) Fail(where, "slurm: expected a table [slurm]");
  return ReadSlurm(*slurm->as_table(), where + ": [slurm]");
}

Sweep ParseSweep(const std::string& text, const std::string& path) {
  const toml::table root = ParseRoot(text, path);
  const SweepSpec spec = ReadSpec(root, path);
  Sweep sweep;
  sweep.path = path;
  sweep.text = text;
  for (const Axis& a : spec.axes) sweep.axes.emplace_back(a.name, a.choices.size());
  sweep.axes.emplace_back("seeds", spec.seeds.size());
  sweep.slurm = ParseSlurmOptions(text, path);
  sweep.runs = Expand(spec);
  if (sweep.runs.empty()) Fail(path, "the sweep has no runs");
  return sweep;
}

Sweep LoadSweep(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ConfigError(path + ": cannot open sweep file");
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  return ParseSweep(text, path);
}

void PrintPlan(const Sweep& sweep, std::ostream& out) {
  out << "sweep " << sweep.path << ": " << sweep.runs.size() << " run"
      << (sweep.runs.size() == 1 ? "" : "s") << " =";
  for (std::size_t i = 0; i < sweep.axes.size(); ++i) {
    out << (i ? " x " : " ") << sweep.axes[i].first << " (" << sweep.axes[i].second << ")";
  }
  out << "; base config " << sweep.runs.front().base << "\n\n";
  out << "| task | label | seed | overrides |\n|---:|---|---:|---|\n";
  for (std::size_t i = 0; i < sweep.runs.size(); ++i) {
    const PlannedRun& r = sweep.runs[i];
    std::string ov;
    for (const auto& [k, v] : r.overrides) ov += (ov.empty() ? "" : ", ") + k + " = " + v;
    out << "| " << i << " | " << (r.config.label.empty() ? "-" : r.config.label) << " | "
        << r.config.seed << " | " << (ov.empty() ? "-" : ov) << " |\n";
  }
}

}  // namespace pcid::eval
