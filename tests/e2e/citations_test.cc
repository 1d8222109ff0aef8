// Citations of the paper ("Can Predicted Dynamics Exist in the Physical World? Diagnostics at the
// Prediction-Control Interface") are held against its LaTeX source: the equation, table and
// figure numbers the README, configs, headers, sources and generated reports cite must be the
// source's, and each citation must sit next to what it cites.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "tests/common/paper_refs.h"

namespace pcid::testing {
namespace {

namespace fs = std::filesystem;

std::string ReadAll(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

fs::path PaperPath() {
  return fs::path(PCID_SOURCE_DIR) / ".." / "shared" / "paper" / "prediction_control_interface.tex";
}

PaperNumbering Numbering() {
  const fs::path paper = PaperPath();
  return fs::exists(paper) ? NumberPaper(ReadAll(paper)) : KnownNumbering();
}

TEST(Citations, KnownNumberingIsTheLatexSources) {
  const fs::path paper = PaperPath();
  if (!fs::exists(paper)) GTEST_SKIP() << paper << " not found; the known numbering is used";
  const PaperNumbering from_source = NumberPaper(ReadAll(paper));
  const PaperNumbering known = KnownNumbering();
  EXPECT_EQ(from_source.equations, known.equations);
  EXPECT_EQ(from_source.tables, known.tables);
  EXPECT_EQ(from_source.figures, known.figures);
  EXPECT_EQ(from_source.equation_count, 33);
  for (const auto& [label, n] : known.equations) {
    EXPECT_TRUE(CitationKeywords().count(label)) << label << " has no keywords";
  }
}

// The checker itself fails on what it should: an off-by-one equation, a missing table, a figure
// cited for the wrong thing.
TEST(Citations, CheckerCatchesWrongNumbers) {
  const PaperNumbering n = KnownNumbering();
  EXPECT_TRUE(CheckCitations("x", "d_rms (eq. 13) and r_spread (eq. 14)", n).empty());
  EXPECT_EQ(CheckCitations("x", "d_rms (eq. 14)", n).size(), 1u);
  EXPECT_EQ(CheckCitations("x", "standardization (eq. 2)", n).size(), 1u);
  EXPECT_EQ(CheckCitations("x", "detection results (Table 2)", n).size(), 1u);
  EXPECT_TRUE(CheckCitations("x", "detection results (Table 3)", n).empty());
  EXPECT_EQ(CheckCitations("x", "see Table 7", n).size(), 1u);
  EXPECT_EQ(CheckCitations("x", "the operators (eqs. 26-34)", n).size(), 2u);  // 34, unnamed
  EXPECT_EQ(CheckCitations("x", "pulse, delay, ... (eqs. 26-33)", n).size(), 0u);
  EXPECT_EQ(CheckCitations("x", "a database table 0 and figures 9", n).size(), 0u);
  EXPECT_EQ(
      CheckCitations("x", "| `d_rms` | ... (eq. 14) |\n| `r_spread` | ... (eq. 14) |", n).size(),
      1u);  // a Markdown row is read alone
  EXPECT_TRUE(CheckCitations("x", "members, mean and std (eqs. 8-10)", n).empty());
  EXPECT_TRUE(CheckCitations("x", "rollout RMSE\n(the paper's Figure 3)", n).empty());
  EXPECT_EQ(CheckCitations("x", "rollout RMSE\n(the paper's Figure 4)", n).size(), 1u);
}

TEST(Citations, EveryCitationInTheProjectIsTheSources) {
  const PaperNumbering n = Numbering();
  const fs::path root(PCID_SOURCE_DIR);
  std::vector<BadCitation> bad;
  int files = 0;
  for (auto it = fs::recursive_directory_iterator(root); it != fs::recursive_directory_iterator();
       ++it) {
    const fs::path& p = it->path();
    const std::string name = p.filename().string();
    // Hidden directories (.git, .venv-gym's installed packages) and build trees are not pcid's.
    if (it->is_directory() && (name.rfind("build", 0) == 0 || name.rfind(".", 0) == 0 ||
                               name == "fixtures" || name == "corpus")) {
      it.disable_recursion_pending();
      continue;
    }
    const std::string ext = p.extension().string();
    if (ext != ".h" && ext != ".cc" && ext != ".md" && ext != ".toml" && ext != ".py" &&
        ext != ".sh" && ext != ".txt") {
      continue;
    }
    if (name == "paper_refs.h" || name == "paper_refs.cc" || name == "citations_test.cc") continue;
    const auto found = CheckCitations(fs::relative(p, root).string(), ReadAll(p), n);
    bad.insert(bad.end(), found.begin(), found.end());
    ++files;
  }
  EXPECT_GT(files, 50);
  for (const BadCitation& b : bad) {
    ADD_FAILURE() << b.file << ":" << b.line << ": " << b.why << "\n    " << b.text;
  }
}

TEST(Citations, ReadmeNamesThePaperByItsTitle) {
  std::string readme = ReadAll(fs::path(PCID_SOURCE_DIR) / "README.md");
  for (char& c : readme) c = c == '\n' ? ' ' : c;  // the title may wrap
  EXPECT_NE(readme.find("Can Predicted Dynamics Exist in the Physical World? Diagnostics at the "
                        "Prediction-Control Interface"),
            std::string::npos);
  EXPECT_EQ(readme.find("Separating the Trigger from the Diagnostic Log*"), std::string::npos);
}

}  // namespace
}  // namespace pcid::testing
