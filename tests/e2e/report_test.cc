// `mcsweep report` of small real sweeps, rendered in headless Chromium (Debian's chromium, which
// deploy/install-deps.sh installs): a screenshot is produced and is not blank, and the rendered
// DOM holds the SVG plots.
#include <gtest/gtest.h>

#include <filesystem>
#include <sstream>

#include "client/query/commands.h"
#include "client/service/commands.h"
#include "common/score.h"
#include "tests/e2e/e2e_util.h"

namespace mcsweep {
namespace {

using test::Count;
using test::RunMcsweep;
using test::TempDir;
using test::WriteFile;

const char* kChromium = "/usr/bin/chromium";

// Runs headless Chromium on `html` with `mode` ("--screenshot=PATH" or "--dump-dom").
test::CommandResult Chromium(const TempDir& dir, const std::string& html, const std::string& mode) {
  return test::RunCommand(
      kChromium,
      {"--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
       "--disable-component-update", "--disable-sync", "--no-first-run",
       "--user-data-dir=" + (dir.path() / "chromium-profile").string(), "--window-size=1000,1400",
       mode, "file://" + html},
      std::chrono::seconds(90));
}

TEST(ReportTest, RendersTheLearningCurvesInARealBrowser) {
  ASSERT_TRUE(std::filesystem::exists(kChromium)) << "deploy/install-deps.sh installs chromium";
  TempDir dir;
  const std::string spec = WriteFile(dir, "grid.yaml", test::kSmallGrid);
  const std::string db = (dir.path() / "r.db").string();
  ASSERT_EQ(RunMcsweep({"run", spec, "--db", db}).exit_code, 0);
  const std::string html = (dir.path() / "report.html").string();
  const auto r = RunMcsweep({"report", "1", "--db", db, "--out", html, "--zoom-from", "50"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string text = test::ReadFile(html);
  // No network at all: every "http" is an SVG namespace, nothing is fetched or linked; the only
  // scripts are the best agent's view and its call, inline.
  EXPECT_EQ(Count(text, "http"), Count(text, "http://www.w3.org/2000/svg"));
  for (const char* fetch : {"src=", "href=", "url(", "@import", "<link"}) {
    EXPECT_EQ(text.find(fetch), std::string::npos) << fetch;
  }
  EXPECT_EQ(Count(text, "<script>"), 2u);
  EXPECT_EQ(Count(text, "<script"), 2u);
  // The best configuration's best agent: its section names the job results ranks first.
  const size_t agent_at = text.find("<h2>The best configuration's agent</h2>");
  ASSERT_NE(agent_at, std::string::npos);
  const size_t agent_end = text.find("<p style=\"color:#777", agent_at);
  {
    auto reader = ResultsReader::Open(db);
    const std::vector<JobResult> jobs = *(*reader)->Results(1);
    const std::vector<ConfigScore> configs =
        ScoreConfigurations(jobs, (*reader)->Objectives(1)->front());
    const ConfigScore& best = configs[BestFirst(configs).front()];
    int64_t job = 0;
    for (const JobResult& j : jobs) {
      if (j.seed == best.best_seed && j.params_json == best.params_json) job = j.job_id;
    }
    EXPECT_NE(text.find("Job " + std::to_string(job) + " (seed " + std::to_string(best.best_seed) +
                        "), the best of"),
              agent_at)
        << text.substr(agent_at, 300);
  }
  // Without it, the report a coordinator serves (the protocol carries no models).
  const std::string without_agent = text.substr(0, agent_at) + text.substr(agent_end);
  EXPECT_EQ(Count(text, "class=\"plot\""), 3u);  // curves, zoom, a sensitivity plot for alpha
  EXPECT_NE(text.find("alpha = 0.25"), std::string::npos);  // the legend names the values
  EXPECT_EQ(Count(text, "class=\"band\""), 6u);             // 3 configurations x (curves, zoom)

  // Read as a big sweep is (nothing kept from the first pass over the runs, the drawn ones read
  // again): the same report, byte for byte.
  {
    ReportCommandOptions lean;
    lean.source.db = db;
    lean.sweep_id = 1;
    lean.out = (dir.path() / "lean.html").string();
    lean.zoom_from = 50;
    lean.keep_rows = 0;
    std::ostringstream out, err;
    ASSERT_EQ(RunReport(lean, out, err), 0) << err.str();
    EXPECT_EQ(test::ReadFile(lean.out), text);
  }

  // From a coordinator serving the same database, page by page: the same report, byte for byte,
  // and the same export.
  {
    test::Process coordinator(MCSWEEP_BINARY,
                              {"coordinator", "--db", db, "--bind", "tcp://127.0.0.1:*"},
                              dir.path() / "c.out", dir.path() / "c.err");
    const std::string endpoint = coordinator.WaitForLine("listening on ", std::chrono::seconds(10));
    ASSERT_FALSE(endpoint.empty()) << coordinator.err();
    const std::string remote = (dir.path() / "remote.html").string();
    ASSERT_EQ(
        RunMcsweep({"report", "1", "--coordinator", endpoint, "--out", remote, "--zoom-from", "50"})
            .exit_code,
        0);
    EXPECT_EQ(test::ReadFile(remote), without_agent);
    const auto a = RunMcsweep({"export", "1", "--episodes", "--db", db});
    const auto b = RunMcsweep({"export", "1", "--episodes", "--coordinator", endpoint});
    ASSERT_EQ(b.exit_code, 0) << b.err;
    EXPECT_EQ(a.out, b.out);
  }

  const std::string png = (dir.path() / "report.png").string();
  const auto shot = Chromium(dir, html, "--screenshot=" + png);
  ASSERT_TRUE(std::filesystem::exists(png)) << shot.err;
  const std::string blank_html = WriteFile(dir, "blank.html", "<!doctype html><title>x</title>");
  const std::string blank_png = (dir.path() / "blank.png").string();
  Chromium(dir, blank_html, "--screenshot=" + blank_png);
  ASSERT_TRUE(std::filesystem::exists(blank_png));
  // A blank page compresses to almost nothing; plots, text and tables do not.
  EXPECT_GT(std::filesystem::file_size(png), 5 * std::filesystem::file_size(blank_png));
  EXPECT_EQ(test::ReadFile(png).substr(1, 3), "PNG");

  const auto dom = Chromium(dir, html, "--dump-dom");
  ASSERT_EQ(dom.exit_code, 0) << dom.err;
  EXPECT_EQ(Count(dom.out, "class=\"plot\""), 3u);
  EXPECT_GE(Count(dom.out, "class=\"series\""), 9u);
  EXPECT_GE(Count(dom.out, "<circle"), 3u);
}

TEST(ReportTest, TwoSweptParametersGetOnePlotPerValueOfTheFirst) {
  TempDir dir;
  const std::string spec = WriteFile(dir, "two.yaml",
                                     "name: two\nalgorithm: qlearning\nepisodes: 20\n"
                                     "parameters:\n  alpha: [0.25, 0.5]\n  gamma: [0.9, 1.0]\n");
  const std::string db = (dir.path() / "r.db").string();
  ASSERT_EQ(RunMcsweep({"run", spec, "--db", db}).exit_code, 0);
  const std::string html = (dir.path() / "two.html").string();
  ASSERT_EQ(RunMcsweep({"report", "1", "--db", db, "--out", html}).exit_code, 0);
  const std::string text = test::ReadFile(html);
  EXPECT_EQ(Count(text, "class=\"plot\""), 4u);  // curves per alpha, sensitivity per axis
  EXPECT_NE(text.find("Total reward per episode, alpha = 0.25"), std::string::npos);
  EXPECT_NE(text.find("Total reward per episode, alpha = 0.5"), std::string::npos);
  const auto bad = RunMcsweep({"report", "1", "--db", db, "--out", html, "--facet-by", "seed"});
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_NE(bad.err.find("--facet-by seed: expected none or a swept parameter (alpha, gamma)"),
            std::string::npos)
      << bad.err;
  // Inside a facet the legend names what varies there.
  EXPECT_EQ(Count(text.substr(0, text.find("<h2>Summary")), ">gamma = 1.0</text>"), 2u);
  EXPECT_EQ(text.find("alpha = 0.5, gamma = 1.0</text>"), std::string::npos);
}

TEST(ReportTest, DegradesGracefullyWithOneEpisodeAndWithOnlyCancelledJobs) {
  TempDir dir;
  const std::string one =
      WriteFile(dir, "one.yaml", "name: one\nalgorithm: qlearning\nepisodes: 1\n");
  const std::string db = (dir.path() / "r.db").string();
  ASSERT_EQ(RunMcsweep({"run", one, "--db", db}).exit_code, 0);
  const std::string html = (dir.path() / "one.html").string();
  const auto r = RunMcsweep({"report", "1", "--db", db, "--out", html});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string text = test::ReadFile(html);
  EXPECT_NE(text.find("Summary"), std::string::npos);
  EXPECT_EQ(Count(text, "class=\"plot\""), 1u);  // no swept parameter: no sensitivity plot
  EXPECT_EQ(RunMcsweep({"report", "9", "--db", db, "--out", html}).exit_code, 2);
  const std::string other = (dir.path() / "other.html").string();
  const auto bad = RunMcsweep({"report", "1", "--db", db, "--out", other, "--max-curves", "0"});
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_NE(bad.err.find("--max-curves: Value 0 not in range 1 to 100"), std::string::npos)
      << bad.err;
  EXPECT_FALSE(std::filesystem::exists(other));
  // A report that cannot be written fails and leaves nothing behind.
  const std::string nowhere = (dir.path() / "no-such-dir" / "r.html").string();
  const auto unwritable = RunMcsweep({"report", "1", "--db", db, "--out", nowhere});
  EXPECT_EQ(unwritable.exit_code, 1);  // not bad input: a failure of the file system
  EXPECT_NE(unwritable.err.find("cannot write " + nowhere), std::string::npos) << unwritable.err;
  EXPECT_FALSE(std::filesystem::exists(nowhere + ".partial"));

  // A sweep cancelled before any job ran, reported over the wire from its coordinator: every
  // job listed as cancelled, no plot of nothing, no "nan".
  const std::string cancelled_db = (dir.path() / "cancelled.db").string();
  test::Process coordinator(MCSWEEP_BINARY,
                            {"coordinator", "--db", cancelled_db, "--bind", "tcp://127.0.0.1:*"},
                            dir.path() / "coord.out", dir.path() / "coord.err");
  const std::string endpoint = coordinator.WaitForLine("listening on ", std::chrono::seconds(10));
  ASSERT_FALSE(endpoint.empty()) << coordinator.err();
  const std::string three = WriteFile(
      dir, "three.yaml",
      "name: three\nalgorithm: qlearning\nepisodes: 10\nparameters:\n  alpha: [0.1, 0.2, 0.3]\n");
  ASSERT_EQ(RunMcsweep({"submit", three, "--coordinator", endpoint}).exit_code, 0);
  ASSERT_EQ(RunMcsweep({"cancel", "1", "--coordinator", endpoint}).exit_code, 0);
  const std::string none = (dir.path() / "cancelled.html").string();
  const auto report = RunMcsweep({"report", "1", "--coordinator", endpoint, "--out", none});
  ASSERT_EQ(report.exit_code, 0) << report.err;
  const std::string cancelled = test::ReadFile(none);
  EXPECT_EQ(Count(cancelled, "1 cancelled</td>"), 3u) << cancelled;
  EXPECT_EQ(Count(cancelled, "class=\"series\""), 0u);
  EXPECT_NE(cancelled.find("no data"), std::string::npos);
  EXPECT_EQ(cancelled.find("nan"), std::string::npos);
}

}  // namespace
}  // namespace mcsweep
