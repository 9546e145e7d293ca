#include "lab/report/table2_report.h"

#include <cmath>
#include <cstdio>
#include <map>
#include <sstream>

#include "engine/rl/eval_stats.h"

namespace report {
namespace {

using nlohmann::json;

// The paper's Table II (published values) at n_obs 2, 6, 12.
struct PaperRow {
  const char* agent;
  double return_mean[3], return_sd[3], success[3], collision[3], nav_time_s[3];
};
constexpr PaperRow kPaper[] = {
    {"DQN",
     {37.45, 25.60, 17.16},
     {9.01, 13.91, 15.85},
     {0.85, 0.65, 0.56},
     {0.13, 0.31, 0.39},
     {5.23, 8.11, 8.34}},
    {"IQN(0.1)",
     {39.42, 33.49, 20.42},
     {7.28, 12.16, 12.43},
     {0.87, 0.74, 0.59},
     {0.09, 0.15, 0.17},
     {5.41, 12.52, 18.52}},
    {"IQN(0.25)",
     {40.36, 32.37, 21.61},
     {8.07, 12.02, 12.88},
     {0.88, 0.72, 0.67},
     {0.10, 0.17, 0.25},
     {5.31, 10.23, 13.23}},
    {"IQN(0.5)",
     {38.47, 29.90, 19.76},
     {8.56, 13.98, 14.72},
     {0.87, 0.73, 0.66},
     {0.11, 0.19, 0.28},
     {5.30, 8.46, 9.46}},
    {"IQN(0.75)",
     {37.62, 25.72, 18.32},
     {9.23, 13.71, 14.22},
     {0.84, 0.69, 0.62},
     {0.13, 0.22, 0.31},
     {5.25, 8.57, 8.60}},
    {"IQN(1.0)",
     {38.70, 23.39, 16.29},
     {7.89, 14.86, 15.47},
     {0.86, 0.67, 0.57},
     {0.12, 0.30, 0.41},
     {5.12, 7.89, 8.05}},
    {"ART-IQN",
     {39.85, 36.43, 24.88},
     {7.23, 13.51, 12.31},
     {0.87, 0.77, 0.70},
     {0.11, 0.17, 0.15},
     {5.32, 8.26, 11.76}},
};
constexpr int kPaperNObs[] = {2, 6, 12};
// The reproduction's targets for ART-IQN at n_obs 2, 6, 12 (docs/reproduction/table2.md).
constexpr double kTargetSuccess[] = {0.92, 0.85, 0.80};

const PaperRow* FindPaper(const std::string& agent) {
  for (const PaperRow& p : kPaper) {
    if (agent == p.agent) return &p;
  }
  return nullptr;
}
int PaperColumn(int n_obs) {
  for (int i = 0; i < 3; ++i) {
    if (kPaperNObs[i] == n_obs) return i;
  }
  return -1;
}

// v with `decimals` decimals ("-" when not finite); signed: always a sign.
std::string Fmt(double v, int decimals, bool is_signed = false) {
  if (!std::isfinite(v)) return "-";
  char buf[64];
  std::snprintf(buf, sizeof(buf), is_signed ? "%+.*f" : "%.*f", decimals, v);
  return buf;
}
std::string PValue(double p) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.3g", p);
  return buf;
}

// A row value by (report, agent, n_obs); NaN when missing or null (e.g. no successful episode).
double RowValue(const json& report, const std::string& agent, int n_obs, const char* key) {
  for (const json& row : report.at("rows")) {
    if (row.value("agent", "") == agent && row.value("n_obs", -1) == n_obs) {
      const json& v = row.value(key, json());
      return v.is_number() ? v.get<double>() : std::nan("");
    }
  }
  return std::nan("");
}

std::vector<bool> Successes(const json& report, const std::string& agent, int n_obs) {
  std::vector<bool> out;
  for (const json& o : report.at("per_episode").at(agent).at(std::to_string(n_obs)).at("outcome"))
    out.push_back(o.is_string() && o.get<std::string>() == "goal");
  return out;
}

struct Suite {
  std::vector<std::string> agents;
  std::vector<int> n_obs;
  int episodes = 0;
};

engine::StatusOr<Suite> CheckSuite(const Table2Input& in) {
  const auto bad = [](const std::string& why) {
    return engine::Status::InvalidArgument("eval", why);
  };
  if (in.seed_reports.empty()) return bad("needs at least one evaluation report");
  if (in.seed_labels.size() != in.seed_reports.size()) return bad("one label per report");
  Suite suite;
  for (size_t r = 0; r < in.seed_reports.size(); ++r) {
    const json& rep = in.seed_reports[r];
    const std::string which = "report " + std::to_string(r + 1) + " (" + in.seed_labels[r] + ")";
    if (!rep.is_object() || !rep.contains("rows") || !rep.contains("n_obs") ||
        !rep.contains("episodes") || !rep.contains("seed"))
      return bad(which + " is not an artiqn eval --json report");
    if (!rep.contains("per_episode"))
      return bad(which + " has no per-episode outcomes (run artiqn eval with --with-episodes)");
    if (r == 0) {
      suite.n_obs = rep.at("n_obs").get<std::vector<int>>();
      suite.episodes = rep.at("episodes").get<int>();
      for (const json& row : rep.at("rows")) {
        const std::string agent = row.value("agent", "");
        bool seen = false;
        for (const std::string& a : suite.agents) seen = seen || a == agent;
        if (!seen) suite.agents.push_back(agent);
      }
    } else if (rep.at("n_obs").get<std::vector<int>>() != suite.n_obs ||
               rep.at("episodes").get<int>() != suite.episodes ||
               rep.at("seed") != in.seed_reports.front().at("seed")) {
      return bad(which + " is of another suite (its seed, n_obs or episodes differ)");
    }
    for (const std::string& agent : suite.agents) {
      for (int n : suite.n_obs) {
        const json& per = rep.at("per_episode");
        if (!per.contains(agent) || !per.at(agent).contains(std::to_string(n)) ||
            per.at(agent).at(std::to_string(n)).at("outcome").size() !=
                static_cast<size_t>(suite.episodes))
          return bad(std::string(which)
                         .append(" lacks the episodes of ")
                         .append(agent)
                         .append(" at n_obs ")
                         .append(std::to_string(n)));
      }
    }
  }
  return suite;
}

// "0.77 [0.70, 0.84]" for a mean over seeds (just "0.77" with one seed).
std::string MeanCell(const engine::SeedMean& m, int decimals) {
  if (m.n == 0 || !std::isfinite(m.mean)) return "-";
  std::string cell = Fmt(m.mean, decimals);
  if (m.n > 1) cell += " [" + Fmt(m.lo, decimals) + ", " + Fmt(m.hi, decimals) + "]";
  return cell;
}

void AggregateTable(std::ostringstream& md, const Table2Input& in, const Suite& suite,
                    const char* key, const char* title, int decimals,
                    const double (PaperRow::*paper)[3]) {
  md << "\n#### " << title << "\n\n| agent |";
  for (int n : suite.n_obs) md << " n_obs " << n << " | paper |";
  md << "\n|---|";
  for (size_t i = 0; i < suite.n_obs.size(); ++i) md << "---|---|";
  md << "\n";
  for (const std::string& agent : suite.agents) {
    md << "| " << agent << " |";
    const PaperRow* p = FindPaper(agent);
    for (int n : suite.n_obs) {
      std::vector<double> values;
      for (const json& rep : in.seed_reports) {
        const double v = RowValue(rep, agent, n, key);
        if (std::isfinite(v)) values.push_back(v);
      }
      md << " " << MeanCell(engine::MeanOverSeeds(values), decimals) << " |";
      const int col = PaperColumn(n);
      md << " "
         << (p != nullptr && paper != nullptr && col >= 0 ? Fmt((p->*paper)[col], decimals) : "-")
         << " |";
    }
    md << "\n";
  }
}

void PerSeedTable(std::ostringstream& md, const json& rep, const std::string& label,
                  const Suite& suite) {
  md << "\n#### " << label << "\n\n| agent |";
  for (const char* metric : {"success", "collision", "timeout"}) {
    for (int n : suite.n_obs) md << " " << metric << " " << n << " |";
  }
  for (int n : suite.n_obs) md << " nav s " << n << " |";
  for (int n : suite.n_obs) md << " return " << n << " |";
  md << "\n|---|";
  for (size_t i = 0; i < 5 * suite.n_obs.size(); ++i) md << "---|";
  md << "\n";
  for (const std::string& agent : suite.agents) {
    md << "| " << agent << " |";
    for (const char* key : {"success_rate", "collision_rate", "timeout_rate"}) {
      for (int n : suite.n_obs) md << " " << Fmt(RowValue(rep, agent, n, key), 2) << " |";
    }
    for (int n : suite.n_obs) md << " " << Fmt(RowValue(rep, agent, n, "nav_time_s"), 2) << " |";
    for (int n : suite.n_obs) {
      md << " " << Fmt(RowValue(rep, agent, n, "return_mean"), 2) << " ± "
         << Fmt(RowValue(rep, agent, n, "return_sd"), 2) << " |";
    }
    md << "\n";
  }
}

void PairedTable(std::ostringstream& md, const Table2Input& in, const Suite& suite) {
  const std::string art = "ART-IQN";
  bool has_art = false;
  for (const std::string& a : suite.agents) has_art = has_art || a == art;
  if (!has_art) return;
  md << "\n### Paired comparison: ART-IQN against each agent on the same environments\n\n"
     << "Success per environment, pooled over the " << in.seed_reports.size()
     << " seed(s): the difference in success rate (ART-IQN minus the other) with its 95% "
        "interval, the environments only one of the two solved, and the exact two-sided "
        "McNemar p-value.\n\n"
     << "| other | n_obs | pairs | ART-IQN | other | difference [95%] | only ART | only other "
        "| p |\n|---|---|---|---|---|---|---|---|---|\n";
  for (const std::string& other : suite.agents) {
    if (other == art) continue;
    for (int n : suite.n_obs) {
      std::vector<bool> a, b;
      for (const json& rep : in.seed_reports) {
        const std::vector<bool> sa = Successes(rep, art, n), sb = Successes(rep, other, n);
        a.insert(a.end(), sa.begin(), sa.end());
        b.insert(b.end(), sb.begin(), sb.end());
      }
      const engine::PairedComparison c = engine::ComparePaired(a, b);
      md << "| " << other << " | " << n << " | " << c.n << " | " << Fmt(c.rate_a, 3) << " | "
         << Fmt(c.rate_b, 3) << " | " << Fmt(c.diff, 3, true) << " [" << Fmt(c.diff_lo, 3, true)
         << ", " << Fmt(c.diff_hi, 3, true) << "] | " << c.only_a << " | " << c.only_b << " | "
         << PValue(c.p_value) << " |\n";
    }
  }
}

void TargetLines(std::ostringstream& md, const Table2Input& in, const Suite& suite) {
  md << "\n### Targets (ART-IQN, mean over seeds)\n\n";
  for (int n : suite.n_obs) {
    const int col = PaperColumn(n);
    if (col < 0) continue;
    std::vector<double> success, collision;
    for (const json& rep : in.seed_reports) {
      success.push_back(RowValue(rep, "ART-IQN", n, "success_rate"));
      collision.push_back(RowValue(rep, "ART-IQN", n, "collision_rate"));
    }
    const double s = engine::MeanOverSeeds(success).mean;
    const double c = engine::MeanOverSeeds(collision).mean;
    const double paper_c = kPaper[6].collision[col];
    md << "- n_obs " << n << ": success " << Fmt(s, 3)
       << " (target >= " << Fmt(kTargetSuccess[col], 2) << ": "
       << (s >= kTargetSuccess[col] ? "met" : "NOT met") << "), collision " << Fmt(c, 3)
       << " (paper " << Fmt(paper_c, 2) << ": " << (c <= paper_c ? "met" : "NOT met") << ")";
    if (n != 2) {
      std::string beaten_by;
      for (const std::string& agent : suite.agents) {
        if (agent.rfind("IQN(", 0) != 0) continue;
        std::vector<double> other;
        for (const json& rep : in.seed_reports)
          other.push_back(RowValue(rep, agent, n, "success_rate"));
        if (engine::MeanOverSeeds(other).mean > s)
          beaten_by += (beaten_by.empty() ? "" : ", ") + agent;
      }
      md << "; at least as good as every fixed alpha: "
         << (beaten_by.empty() ? "met" : "NOT met (higher: " + beaten_by + ")");
    }
    md << "\n";
  }
}

engine::StatusOr<std::string> Render(const Table2Input& input) {
  engine::StatusOr<Suite> suite_or = CheckSuite(input);
  if (!suite_or.ok()) return suite_or.status();
  const Suite& suite = *suite_or;
  std::ostringstream md;
  md << "### Aggregated over " << input.seed_reports.size()
     << " training seed(s): mean [Student-t 95% interval over seeds] beside the paper\n\n"
     << "Suite seed " << input.seed_reports.front().at("seed").dump() << ", " << suite.episodes
     << " environments per n_obs, the same for every agent.\n";
  AggregateTable(md, input, suite, "success_rate", "Success rate", 2, &PaperRow::success);
  AggregateTable(md, input, suite, "collision_rate", "Collision rate", 2, &PaperRow::collision);
  AggregateTable(md, input, suite, "timeout_rate", "Timeout rate", 2, nullptr);
  AggregateTable(md, input, suite, "nav_time_s", "Navigation time of successful episodes [s]", 2,
                 &PaperRow::nav_time_s);
  AggregateTable(md, input, suite, "return_mean", "Average episodic return", 2,
                 &PaperRow::return_mean);
  PairedTable(md, input, suite);
  TargetLines(md, input, suite);
  md << "\n### Per seed\n";
  for (size_t r = 0; r < input.seed_reports.size(); ++r)
    PerSeedTable(md, input.seed_reports[r], input.seed_labels[r], suite);
  return md.str();
}

}  // namespace

engine::StatusOr<std::string> RenderTable2Markdown(const Table2Input& input) {
  try {
    return Render(input);
  } catch (const json::exception& e) {
    // Reports with the right keys but wrong types (hand-edited, or from another tool).
    return engine::Status::InvalidArgument("eval", std::string("malformed report: ") + e.what());
  }
}

}  // namespace report
