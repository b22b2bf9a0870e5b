#include "client/report/importance.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>

#include "common/params.h"
#include "common/text.h"

namespace mcsweep {

namespace {

// The group of each configuration by its value of `parameter`.
std::vector<int> Groups(const std::vector<ConfigScore>& configs, const std::string& parameter,
                        int* count) {
  std::vector<std::string> text;
  std::vector<double> number;
  bool numeric = true;
  for (const ConfigScore& c : configs) {
    text.push_back(ParamText(c.params_json, parameter));
    const auto v = ParseDouble(text.back());
    numeric = numeric && v.has_value();
    number.push_back(v.value_or(0));
  }
  std::map<std::string, int> distinct;
  for (const std::string& t : text) distinct.emplace(t, static_cast<int>(distinct.size()));
  const size_t n = configs.size();
  const int bins = static_cast<int>(std::clamp<size_t>(n / 5, 2, 10));
  std::vector<int> group(n);
  // Group by value where the values repeat (a grid: 3 values of alpha are 3 groups, each the
  // mean of several configurations); equal-count bins where nearly every value is new (a search).
  if (!numeric || distinct.size() <= std::max<size_t>(static_cast<size_t>(bins), n / 2)) {
    for (size_t i = 0; i < n; ++i) group[i] = distinct.at(text[i]);
    *count = static_cast<int>(distinct.size());
    return group;
  }
  // Equal-count bins by rank (ties by position).
  std::vector<size_t> order(n);
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(),
                   [&](size_t a, size_t b) { return number[a] < number[b]; });
  for (size_t r = 0; r < n; ++r) group[order[r]] = static_cast<int>(r * bins / n);
  *count = bins;
  return group;
}

}  // namespace

std::vector<Importance> ParameterImportance(const std::vector<ConfigScore>& all,
                                            const std::vector<std::string>& parameters) {
  std::vector<Importance> out;
  for (const std::string& p : parameters) {
    // Over the configurations that have it (a conditional parameter exists in some).
    std::vector<ConfigScore> configs;
    for (const ConfigScore& c : all) {
      if (!ParamText(c.params_json, p).empty()) configs.push_back(c);
    }
    if (configs.size() < 2) continue;
    const double n = static_cast<double>(configs.size());
    double mean = 0;
    for (const ConfigScore& c : configs) mean += c.score / n;
    double total = 0;
    for (const ConfigScore& c : configs) total += (c.score - mean) * (c.score - mean);
    Importance imp;
    imp.parameter = p;
    const std::vector<int> group = Groups(configs, p, &imp.groups);
    std::vector<double> sum(static_cast<size_t>(imp.groups), 0.0);
    std::vector<int> size(static_cast<size_t>(imp.groups), 0);
    for (size_t i = 0; i < configs.size(); ++i) {
      sum[static_cast<size_t>(group[i])] += configs[i].score;
      ++size[static_cast<size_t>(group[i])];
    }
    double between = 0;
    for (size_t g = 0; g < sum.size(); ++g) {
      if (size[g] == 0) continue;
      const double m = sum[g] / size[g];
      between += size[g] * (m - mean) * (m - mean);
    }
    imp.eta_squared = total > 0 ? between / total : 0;
    out.push_back(imp);
  }
  std::stable_sort(out.begin(), out.end(), [](const Importance& a, const Importance& b) {
    return a.eta_squared > b.eta_squared;
  });
  return out;
}

}  // namespace mcsweep
