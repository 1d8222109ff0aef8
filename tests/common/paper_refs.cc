#include "tests/common/paper_refs.h"

#include <algorithm>
#include <cctype>
#include <regex>
#include <sstream>

namespace pcid::testing {
namespace {

std::string Lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

// The LaTeX without comments (an unescaped % to the end of the line).
std::string StripComments(const std::string& latex) {
  std::string out;
  std::istringstream in(latex);
  std::string line;
  while (std::getline(in, line)) {
    for (std::size_t i = 0; i < line.size(); ++i) {
      if (line[i] == '%' && (i == 0 || line[i - 1] != '\\')) {
        line.resize(i);
        break;
      }
    }
    out += line + "\n";
  }
  return out;
}

std::string LabelIn(const std::string& text) {
  const std::size_t at = text.find("\\label{");
  if (at == std::string::npos) return "";
  const std::size_t end = text.find('}', at);
  return text.substr(at + 7, end - at - 7);
}

bool Unnumbered(const std::string& row) {
  return row.find("\\notag") != std::string::npos || row.find("\\nonumber") != std::string::npos;
}

// Splits an align body into its rows (at \\ outside braces).
std::vector<std::string> AlignRows(const std::string& body) {
  std::vector<std::string> rows;
  std::string cur;
  int depth = 0;
  for (std::size_t i = 0; i < body.size(); ++i) {
    if (body[i] == '{') ++depth;
    if (body[i] == '}') --depth;
    if (depth == 0 && body.compare(i, 2, "\\\\") == 0) {
      rows.push_back(cur);
      cur.clear();
      ++i;
      continue;
    }
    cur += body[i];
  }
  rows.push_back(cur);
  return rows;
}

}  // namespace

PaperNumbering NumberPaper(const std::string& latex_in) {
  const std::string latex = StripComments(latex_in);
  PaperNumbering n;
  int tables = 0, figures = 0;
  const std::regex begin(R"(\\begin\{(equation|align|table|figure)(\*?)\})");
  auto it = std::sregex_iterator(latex.begin(), latex.end(), begin);
  for (; it != std::sregex_iterator(); ++it) {
    const std::string env = (*it)[1], star = (*it)[2];
    const std::size_t body_begin = static_cast<std::size_t>(it->position() + it->length());
    const std::string end_tag = "\\end{" + env + star + "}";
    const std::size_t body_end = latex.find(end_tag, body_begin);
    const std::string body = latex.substr(body_begin, body_end - body_begin);
    if (env == "equation" && star.empty()) {
      if (Unnumbered(body)) continue;
      ++n.equation_count;
      const std::string label = LabelIn(body);
      n.equations[label.empty() ? "unlabeled:" + std::to_string(n.equation_count) : label] =
          n.equation_count;
    } else if (env == "align" && star.empty()) {
      for (const std::string& row : AlignRows(body)) {
        if (Unnumbered(row) || row.find_first_not_of(" \n\t") == std::string::npos) continue;
        ++n.equation_count;
        const std::string label = LabelIn(row);
        n.equations[label.empty() ? "unlabeled:" + std::to_string(n.equation_count) : label] =
            n.equation_count;
      }
    } else if (env == "table" || env == "figure") {
      // Each \caption takes the next number (figure and figure* share one counter); a float
      // may hold several, each followed by its \label.
      std::map<std::string, int>& map = env == "table" ? n.tables : n.figures;
      int& counter = env == "table" ? tables : figures;
      for (std::size_t at = body.find("\\caption"); at != std::string::npos;
           at = body.find("\\caption", at + 1)) {
        const std::size_t next = body.find("\\caption", at + 1);
        map[LabelIn(body.substr(at, next == std::string::npos ? std::string::npos : next - at))] =
            ++counter;
      }
    }
  }
  return n;
}

PaperNumbering KnownNumbering() {
  PaperNumbering n;
  const char* labels[] = {"eq:controlled-direct-composed",
                          "eq:state-direct-composed",
                          "eq:proposal",
                          "eq:standardization",
                          "eq:forward-difference",
                          "eq:state-envelope",
                          "eq:action-envelope",
                          "eq:ensemble-member",
                          "eq:ensemble-mean",
                          "eq:ensemble-std",
                          "eq:spread-step",
                          "eq:spread-scale",
                          "eq:transition-rms",
                          "eq:spread-residual",
                          "eq:ensemble-spread",
                          "eq:max",
                          "eq:threshold",
                          "eq:trigger",
                          "eq:auc",
                          "eq:rollout-rmse",
                          "eq:auxiliary-predictors",
                          "eq:ensemble-rollout",
                          "unlabeled:23",
                          "unlabeled:24",
                          "unlabeled:25",
                          "eq:random-direction",
                          "eq:smooth-displacement",
                          "eq:delayed-suffix",
                          "eq:compressed-indices",
                          "eq:compressed-segment",
                          "eq:rotated-increments",
                          "eq:rotation-reconstruction",
                          "eq:goal-edits"};
  for (const char* l : labels) n.equations[l] = ++n.equation_count;
  n.tables = {{"tab:semantics", 1}, {"tab:corruptions", 2}, {"tab:detection", 3}};
  n.figures = {{"fig:interface", 1},
               {"fig:pusht-qualitative", 2},
               {"fig:history", 3},
               {"fig:archived-distributions", 4},
               {"fig:archived-family-severity", 5}};
  return n;
}

const std::map<std::string, std::vector<std::string>>& CitationKeywords() {
  static const std::map<std::string, std::vector<std::string>> k = {
      {"eq:controlled-direct-composed",
       {"direct/composed", "composed", "d_consist", "delta^{f,a}", "semigroup",
        "variable-horizon"}},
      {"eq:state-direct-composed", {"autonomous", "delta^f"}},
      {"eq:proposal", {"proposal", "window", "k + 1", "decoded"}},
      {"eq:standardization", {"standardiz"}},
      {"eq:forward-difference",
       {"forward difference", "forward-difference", "delta^p", "binomial"}},
      {"eq:state-envelope",
       {"r^z", "rz1", "rz2", "rz3", "c^z", "c_z", "r_state", "state-difference", "reference scale",
        "v^z", "c_p"}},
      {"eq:action-envelope",
       {"r^a", "ra1", "ra2", "c^a", "c_a", "r_cmd", "command-difference", "reference scale",
        "v^a"}},
      {"eq:ensemble-member", {"member", "f_m", "ensemble"}},
      {"eq:ensemble-mean", {"mean", "mu"}},
      {"eq:ensemble-std", {"std", "sigma", "m - 1", "m-1"}},
      {"eq:spread-step", {"e^sr", "e_sr", "lambda", "spread floor", "spread-scaled"}},
      {"eq:spread-scale", {"c_sr", "spread reference", "spread_margin", "v_sr", "b_sr"}},
      {"eq:transition-rms", {"d_rms", "kdrms", "transition rmse", "transition residual"}},
      {"eq:spread-residual", {"r_spread", "krspread", "spread-scaled"}},
      {"eq:ensemble-spread", {"uncertainty", "ensemble spread", "\"u\"", "`u`", " u ", "u)", "ku"}},
      {"eq:max", {"d_max", "kdmax", "heterogeneous", "max{r_state"}},
      {"eq:threshold", {"tau", "threshold", "k = 1 +", "d_(k)", "571"}},
      {"eq:trigger", {"trigger"}},
      {"eq:auc", {"auc", "mann-whitney", "roc"}},
      {"eq:rollout-rmse", {"rmse"}},
      {"eq:auxiliary-predictors", {"history", "direct", "auxiliary"}},
      {"eq:ensemble-rollout", {"ensemble", "fed back", "rollout"}},
      {"unlabeled:23", {"r_pair", "pair"}},
      {"unlabeled:24", {"r_pair", "pair", "triangle"}},
      {"unlabeled:25", {"r_pair", "pair"}},
      {"eq:random-direction", {"direction", "v =", "g ~", "n(0"}},
      {"eq:smooth-displacement", {"pulse"}},
      {"eq:delayed-suffix", {"delay"}},
      {"eq:compressed-indices", {"compress"}},
      {"eq:compressed-segment", {"compress"}},
      {"eq:rotated-increments", {"rotat"}},
      {"eq:rotation-reconstruction", {"rotat"}},
      {"eq:goal-edits", {"reorder", "shift", "goal"}},
      {"tab:semantics",
       {"semantic", "supports", "does not establish", "signal", "interpretation", "meaning",
        "table1"}},
      {"tab:corruptions", {"operator", "perturbation", "famil"}},
      {"tab:detection", {"detection", "auc", "result", "point estimate"}},
      {"fig:interface", {"interface"}},
      {"fig:pusht-qualitative", {"demonstration", "qualitative"}},
      {"fig:history", {"rollout", "rmse"}},
      {"fig:archived-distributions", {"distribution", "histogram"}},
      {"fig:archived-family-severity", {"detection", "fraction", "severity", "s > 1"}},
  };
  return k;
}

namespace {

// "13", "11, 12, 14", "8-10", "4 and 5" -> the numbers.
std::vector<int> Numbers(const std::string& list) {
  std::vector<int> out;
  const std::regex item(R"((\d+)(?:\s*[-–]\s*(\d+))?)");
  for (auto it = std::sregex_iterator(list.begin(), list.end(), item); it != std::sregex_iterator();
       ++it) {
    const int a = std::stoi((*it)[1]);
    const int b = (*it)[2].matched ? std::stoi((*it)[2]) : a;
    for (int v = a; v <= std::min(b, a + 50); ++v) out.push_back(v);
  }
  return out;
}

// The label numbered `number` in one of the maps, or "".
std::string LabelOf(const std::map<std::string, int>& m, int number) {
  for (const auto& [label, n] : m) {
    if (n == number) return label;
  }
  return "";
}

// The lines of `text`.
std::vector<std::string> SplitLines(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) lines.push_back(line);
  return lines;
}

// Line i and its neighbours (`context` before, `after` after), lowercased, one per line. A
// Markdown table row stands alone: its neighbours are other rows about other things.
std::string NearText(const std::vector<std::string>& lines, std::size_t i, int context, int after) {
  const std::string& line = lines[i];
  const bool row = line.find_first_not_of(" \t") != std::string::npos &&
                   line[line.find_first_not_of(" \t")] == '|';
  std::string near;
  const std::size_t first = row ? i : i >= std::size_t(context) ? i - std::size_t(context) : 0;
  const std::size_t last = row ? i : std::min(lines.size() - 1, i + std::size_t(after));
  for (std::size_t j = first; j <= last; ++j) near += Lower(lines[j]) + "\n";
  return near;
}

// Checks one citation `kind` `list` (e.g. "eqs." "6-18") on line `line_no` against `map` and the
// text `near` it, appending what is wrong to *bad.
void CheckCitation(const std::string& file, int line_no, const std::string& line,
                   const std::string& kind, const std::string& list,
                   const std::map<std::string, int>& map, const std::string& near,
                   std::vector<BadCitation>* bad) {
  const std::vector<int> cited = Numbers(list);
  auto named = [&](const std::string& label) {
    const auto& words = CitationKeywords().at(label);
    return std::any_of(words.begin(), words.end(),
                       [&](const std::string& w) { return near.find(w) != std::string::npos; });
  };
  // A long range ("eqs. 6-18") summarizes: every number must exist and one must be named.
  // Anything else cites each of its numbers for itself.
  const bool span = cited.size() > 3 && cited.back() - cited.front() + 1 == int(cited.size());
  bool any_named = false;
  for (int number : cited) {
    const std::string label = LabelOf(map, number);
    if (label.empty()) {
      bad->push_back({file, line_no, line,
                      kind + " " + std::to_string(number) + " does not exist in the paper"});
      continue;
    }
    const bool ok = named(label);
    any_named = any_named || ok;
    if (!span && !ok) {
      bad->push_back(
          {file, line_no, line,
           kind + " " + std::to_string(number) + " is " + label + ", which nothing nearby names"});
    }
  }
  if (span && !any_named) {
    bad->push_back({file, line_no, line, kind + " " + list + ": nothing nearby names any of them"});
  }
}

}  // namespace

std::vector<BadCitation> CheckCitations(const std::string& file, const std::string& text,
                                        const PaperNumbering& numbering, int context) {
  const int after = std::min(context, 2);
  const std::vector<std::string> lines = SplitLines(text);
  // Equations in any case ("eq.", "Eqs.", "equation"); tables and figures capitalized, as the
  // paper's are cited ("Table 3", "Figures 4-5"), so that a sentence about a database table is
  // not taken for one.
  const std::string numbers = R"(((?:\d+)(?:\s*(?:,|-|–|and)\s*\d+)*))";
  const std::regex cite(R"(\b([Ee]qs?\.|[Ee]quations?|Tables?|Figures?|Figs?\.)\s+)" + numbers);
  std::vector<BadCitation> bad;
  for (std::size_t i = 0; i < lines.size(); ++i) {
    const std::string& line = lines[i];
    const std::string near = NearText(lines, i, context, after);
    for (auto it = std::sregex_iterator(line.begin(), line.end(), cite);
         it != std::sregex_iterator(); ++it) {
      const std::string kind = Lower((*it)[1]);
      const std::map<std::string, int>& map = kind.rfind("eq", 0) == 0    ? numbering.equations
                                              : kind.rfind("tab", 0) == 0 ? numbering.tables
                                                                          : numbering.figures;
      CheckCitation(file, int(i + 1), line, kind, (*it)[2], map, near, &bad);
    }
  }
  return bad;
}

}  // namespace pcid::testing
