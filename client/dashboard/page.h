// The dashboard's page: one HTML document with its script and style inline, so it needs nothing
// from the network. Every string from the database is put on the page as text (textContent),
// never as markup.
#ifndef MCSWEEP_CLIENT_DASHBOARD_PAGE_H_
#define MCSWEEP_CLIENT_DASHBOARD_PAGE_H_

#include <string_view>

namespace mcsweep {

std::string_view DashboardPage();

}  // namespace mcsweep

#endif  // MCSWEEP_CLIENT_DASHBOARD_PAGE_H_
