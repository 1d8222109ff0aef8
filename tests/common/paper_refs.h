// The paper's numbering, as its LaTeX source gives it, and a checker for the citations pcid writes
// ("eq. 13", "eqs. 11, 12, 14", "Table 3", "Figure 5"): every number must be one the paper has,
// and the text around it must name what that equation, table or figure is about.
#pragma once

#include <map>
#include <set>
#include <string>
#include <vector>

namespace pcid::testing {

struct PaperNumbering {
  std::map<std::string, int> equations;  // label -> number (unlabeled equations count too)
  std::map<std::string, int> tables;     // label -> number
  std::map<std::string, int> figures;    // label -> number
  int equation_count = 0;
};

// Numbers equations (equation and align environments, one per align row without \notag or
// \nonumber), tables and figures in document order, as LaTeX's article class does.
PaperNumbering NumberPaper(const std::string& latex);

// The numbering the checker uses when the LaTeX source is absent: the paper's, as of its
// version of August 19, 2026. The citations test checks that it equals NumberPaper's.
PaperNumbering KnownNumbering();

// What each numbered thing is about: words of which at least one must appear near a citation.
const std::map<std::string, std::vector<std::string>>& CitationKeywords();

struct BadCitation {
  std::string file;
  int line = 0;
  std::string text;
  std::string why;
};

// Checks every citation in `text` (named `file` in the findings): each cited equation, table
// and figure number exists, and the citing line or the `context` lines before it contain a
// keyword of the cited item.
std::vector<BadCitation> CheckCitations(const std::string& file, const std::string& text,
                                        const PaperNumbering& numbering, int context = 3);

}  // namespace pcid::testing
