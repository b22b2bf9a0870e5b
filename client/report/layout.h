// The report's page, inside: how a sweep's configurations are grouped, ranked and laid out in
// plots (Layout), and the plots and sections that BuildReport (report.h) puts together. Internal
// to client/report/.
#ifndef MCSWEEP_CLIENT_REPORT_LAYOUT_H_
#define MCSWEEP_CLIENT_REPORT_LAYOUT_H_

#include <cmath>
#include <cstdint>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "client/report/report.h"
#include "client/report/stats.h"
#include "common/records.h"
#include "common/score.h"

namespace mcsweep::report_page {

// By default curves are faceted by the first swept parameter only when it takes at most this many
// values; so many is also the most values a colour legend names.
inline constexpr size_t kMaxFacets = 10;

// Plain text, for tooltips (which are escaped): "none" for a missing value.
std::string Plain(double v, int decimals);

// HTML, for the table: a dash for a missing value.
std::string Fixed(double v, int decimals);

// A parameter's value as labels show it: a number that needs more than six digits short
// (ShortNumber: 1.47e-4), anything else as the sweep wrote it.
std::string Display(const std::string& value);

// One configuration of the sweep: the jobs that differ only in their seed.
struct Config {
  std::string label;  // the swept parameters: "alpha = 0.25, gamma = 0.9"; or "member 2"
  bool member = false;  // a PBT member: labelled by its number, never by its last parameters
  std::vector<std::pair<std::string, std::string>> swept;  // (parameter, value), in file order
  std::string params_json;
  size_t rank = 0;  // 0 for the best (common/score.h)
  std::vector<const JobResult*> jobs;
  std::vector<const RunSummary*> summaries;  // one per job with episodes
  // The episodes of those loaded (all of them for a drawn configuration), not copied.
  std::vector<const std::vector<EpisodeResult>*> runs;
  std::vector<uint64_t> run_seeds;         // the seed of each of `runs`
  std::vector<const JobResult*> run_jobs;  // and its job
  // Across seeds, per episode: the mean of the seeds' moving averages and its 95% half-width.
  std::vector<double> x, mean, lo, hi, steps_mean;
  // Its jobs' scores (the objective's values) over seeds: the mean is the configuration's
  // score as the objective aggregates seeds, the interval the mean's.
  MeanInterval final_score;
  double goal_share = NAN;   // of the last `window` episodes, over seeds
  double first_goal = NAN;   // mean over seeds of the first episode that reached the goal
  int seeds_without_goal = 0;
  double eval = NAN;     // mean over seeds of the last greedy evaluation
  double seconds = NAN;  // mean wall time of one run
};

// The value of swept parameter `key` in the configuration, read once when it was made ("" for a
// parameter not swept).
const std::string& SweptValue(const Config& c, const std::string& key);

// "alpha = 0.5, gamma = 0.9": the swept parameters but `except`.
std::string LabelWithout(const Config& c, const std::string& except);

// The learning curves: per episode, the mean over the runs of their moving averages.
void SummariseCurves(Config& c, int window);

// Whether `values` (NaNs skipped) are all <= -1, or all >= 1 when `positive`, and span more than
// a factor of 30: then a log axis of their size shows them all (an agent that never reaches
// Mountain Car's goal scores -25,000, one that does -150).
bool SpansDecades(const std::vector<double>& values, bool positive, double* smallest,
                  double* largest);

// The values `key` takes across `configs`, in order of first appearance.
std::vector<std::string> DistinctValues(const std::vector<Config>& configs, const std::string& key);

size_t IndexOf(const std::vector<std::string>& values, const std::string& v);

// How a report groups a sweep: its configurations, and the plots of learning curves with the
// configurations each draws. Holds pointers into itself and into the data: not copied or moved.
struct Layout {
  struct Facet {
    std::string title;  // "alpha = 0.5"; empty without facets
    std::vector<const Config*> all, drawn;
  };
  std::vector<std::string> swept;
  std::vector<Config> configs;
  std::string facet_key;  // empty: one set of curves
  // Population-based training: each configuration is a member (its seeds), labelled so; its
  // parameters are those of its last generation, which did not train it alone.
  bool pbt = false;
  const char* unit = "configuration";  // what a configuration is called: "member" under PBT
  bool full_grid = false;  // every combination of the swept parameters' values is a configuration
  std::vector<Facet> facets;
  Objective objective;                     // what ranks the configurations: the sweep's
  std::vector<ConfigScore> scores;         // of every configuration, in the order tried
  std::map<int64_t, RunSummary> computed;  // summaries made here from episodes

  Layout(const ReportData& data, const ReportOptions& options);
  // PBT: each configuration labelled by the members its jobs are (from `lineage`).
  void LabelMembers(const std::vector<LineageStep>& lineage);
  Layout(const Layout&) = delete;
  Layout& operator=(const Layout&) = delete;
};

// The better ranked first.
bool RanksHigher(const Config* a, const Config* b);

// What the configurations are ranked by, as the page names it in a sentence: "final score",
// "greedy evaluation", "distance (lower is better)".
std::string ScoreWords(const Objective& objective);
// The same as a column's or an axis's title: "final score (last 100)".
std::string ScoreHeader(const Objective& objective);

// The plots of the page (client/report/plots.cc).
// Per facet: the total reward, the zoom if asked for, the steps where the trainer has them.
std::string LearningCurves(const Layout& layout, const ReportOptions& options,
                           const ReportData& data);
// A line per scored configuration through an axis per swept parameter (log where the sweep draws
// it so) and one for its score (client/report/parallel.cc); "" for fewer than two.
std::string ParallelCoordinates(const Layout& layout, const ReportData& data);
// The final score of every configuration against swept parameter `k`.
std::string SensitivityPlot(const Layout& layout, const std::string& k,
                            const ReportOptions& options, const ReportData& data);

}  // namespace mcsweep::report_page

#endif  // MCSWEEP_CLIENT_REPORT_LAYOUT_H_
