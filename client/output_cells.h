// What every query output shares: number and CSV cells, parameters as JSON or by name, aligned
// tables, and rows as a table, CSV or JSON. Internal to client/query/ and client/agents/.
#ifndef MCSWEEP_CLIENT_OUTPUT_CELLS_H_
#define MCSWEEP_CLIENT_OUTPUT_CELLS_H_

#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace mcsweep {

using OrderedJson = nlohmann::ordered_json;  // members in the order written

// `v` with `decimals` decimals; "" for NaN.
std::string Num(double v, int decimals);
// `v` in shortest round-trip form; "" for NaN.
std::string Optional(double v);
// `s` as one CSV field, quoted where it must be.
std::string CsvField(const std::string& s);
// A job's parameters: the object itself (null when the text is not JSON).
OrderedJson ParamsJson(const std::string& params_json);
// A job's parameter values as text, by name.
std::map<std::string, std::string> ParamMap(const std::string& params_json);
// A table's cell of parameter `name` in `fields` (ParamMap's): its value, or "-" where the job
// does not have it (a conditional parameter whose condition does not hold).
std::string ParamCell(const std::map<std::string, std::string>& fields, const std::string& name);
// `rows` under `header`, each column as wide as its widest cell, two spaces between; long reals
// short (ShortNumbers: the fewest digits that keep a column's values apart).
std::string Table(const std::vector<std::string>& header,
                  std::vector<std::vector<std::string>> rows);
// Rows as a table, CSV or a JSON array of objects (numbers where a cell reads as one).
std::string Rows(const std::vector<std::string>& header,
                 const std::vector<std::vector<std::string>>& rows, const std::string& format);

}  // namespace mcsweep

#endif  // MCSWEEP_CLIENT_OUTPUT_CELLS_H_
