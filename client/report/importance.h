// How much of the spread of configurations' scores (common/score.h) each swept parameter
// explains, as optuna-dashboard's importance shows it: the correlation ratio eta^2 of the
// parameter's marginal, the share of the scores' variance between the groups of configurations
// that share a value of it (numeric parameters with more distinct values than groups are cut
// into equal-count bins by rank, at most 10 and at least 5 configurations a bin). Each
// parameter is measured on its own, so the shares need not sum to 1, and with few
// configurations a parameter that does nothing still explains some variance by chance (about
// (groups - 1) / (configurations - 1)). Pure functions.
#ifndef MCSWEEP_CLIENT_REPORT_IMPORTANCE_H_
#define MCSWEEP_CLIENT_REPORT_IMPORTANCE_H_

#include <string>
#include <vector>

#include "common/score.h"

namespace mcsweep {

struct Importance {
  std::string parameter;
  double eta_squared = 0;  // in [0, 1]
  int groups = 0;
};
// Each of `parameters` over the scored `configs` that have it (a conditional parameter exists in
// some), most important first (ties in the given order); one that fewer than 2 have is left out.
std::vector<Importance> ParameterImportance(const std::vector<ConfigScore>& configs,
                                            const std::vector<std::string>& parameters);

}  // namespace mcsweep

#endif  // MCSWEEP_CLIENT_REPORT_IMPORTANCE_H_
