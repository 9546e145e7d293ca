// artiqn table2-report: the reproduction tables (markdown) from per-seed `artiqn eval --json
// --with-episodes` reports of the same suite.
#include <fstream>
#include <iostream>
#include <memory>

#include "cli/commands.h"
#include "engine/blob.h"
#include "engine/status.h"
#include "lab/report/table2_report.h"

namespace cli {
namespace {

struct ReportOptions {
  std::vector<std::string> eval;
  std::vector<std::string> labels;
  std::string out;  // empty: stdout
};

int RunReport(const ReportOptions& o) {
  report::Table2Input input;
  for (size_t i = 0; i < o.eval.size(); ++i) {
    engine::StatusOr<std::vector<uint8_t>> bytes = engine::ReadFileBytes(o.eval[i], 256 << 20);
    if (!bytes.ok()) {
      std::cerr << "artiqn table2-report: --eval: " << bytes.status().message() << "\n";
      return kExitBadInput;
    }
    nlohmann::json rep = nlohmann::json::parse(bytes->begin(), bytes->end(), nullptr, false);
    if (rep.is_discarded()) {
      std::cerr << "artiqn table2-report: --eval: " << o.eval[i] << " is not JSON\n";
      return kExitBadInput;
    }
    input.seed_reports.push_back(std::move(rep));
    input.seed_labels.push_back(i < o.labels.size() ? o.labels[i] : o.eval[i]);
  }
  if (!o.labels.empty() && o.labels.size() != o.eval.size()) {
    std::cerr << "artiqn table2-report: --label: give one per --eval (or none)\n";
    return kExitBadInput;
  }
  engine::StatusOr<std::string> md = report::RenderTable2Markdown(input);
  if (!md.ok()) {
    std::cerr << "artiqn table2-report: " << md.status().ToString() << "\n";
    return kExitBadInput;
  }
  if (o.out.empty()) {
    std::cout << *md;
    return kExitOk;
  }
  const engine::Status s =
      engine::WriteFileAtomic(o.out, std::vector<uint8_t>(md->begin(), md->end()));
  if (!s.ok()) {
    std::cerr << "artiqn table2-report: --out: " << s.message() << "\n";
    return kExitFailure;
  }
  return kExitOk;
}

}  // namespace

void AddTable2ReportCommand(CLI::App* app, int* exit_code) {
  auto o = std::make_shared<ReportOptions>();
  CLI::App* cmd = app->add_subcommand(
      "table2-report", "Markdown tables of Table II over seeds (from eval --json --with-episodes)");
  cmd->add_option("--eval", o->eval, "per-seed evaluation report(s) of one suite")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("--label", o->labels, "a name per report, e.g. \"seed 1\"");
  cmd->add_option("--out", o->out, "markdown file to write (default: stdout)");
  cmd->callback([o, exit_code] { *exit_code = RunReport(*o); });
}

}  // namespace cli
