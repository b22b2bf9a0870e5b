// The dashboard's page (client/dashboard/page.html: its script and style inline, every string
// from the database put on it as text, never as markup) and what it loads besides itself, the
// files deploy/fetch-web-deps.sh fetched and verified (uPlot, MIT licensed: UPlotLicense()).
// Compiled into the binary: the page needs nothing from the network.
#ifndef MCSWEEP_CLIENT_DASHBOARD_ASSETS_H_
#define MCSWEEP_CLIENT_DASHBOARD_ASSETS_H_

#include <string_view>

namespace mcsweep {

std::string_view DashboardPage();
// A job's page (client/dashboard/job_page.html): the agent view's script goes in at
// /*AGENT_VIEW_JS*/.
std::string_view JobPage();
std::string_view UPlotJs();
std::string_view UPlotCss();
std::string_view UPlotLicense();

}  // namespace mcsweep

#endif  // MCSWEEP_CLIENT_DASHBOARD_ASSETS_H_
