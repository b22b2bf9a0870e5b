#include "client/output_cells.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "common/params.h"
#include "common/text.h"

namespace mcsweep {

std::string Num(double v, int decimals) {
  return std::isnan(v) ? std::string() : fmt::format("{:.{}f}", v, decimals);
}

std::string Optional(double v) { return std::isnan(v) ? std::string() : FormatDouble(v); }

std::string CsvField(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string out = "\"";
  for (const char c : s) out += c == '"' ? std::string("\"\"") : std::string(1, c);
  return out + "\"";
}

OrderedJson ParamsJson(const std::string& params_json) {
  return OrderedJson::parse(params_json, nullptr, /*allow_exceptions=*/false);
}

std::map<std::string, std::string> ParamMap(const std::string& params_json) {
  std::map<std::string, std::string> out;
  for (auto& [k, v] : ParamFields(params_json)) out[k] = std::move(v);
  return out;
}

std::string Table(const std::vector<std::string>& header,
                  std::vector<std::vector<std::string>> rows) {
  // Long reals short, as few digits as keep each column's values apart (common/text.h).
  for (size_t c = 0; c < header.size(); ++c) {
    std::vector<std::string> column;
    for (const auto& row : rows) column.push_back(c < row.size() ? row[c] : "");
    column = ShortNumbers(std::move(column));
    for (size_t r = 0; r < rows.size(); ++r) {
      if (c < rows[r].size()) rows[r][c] = std::move(column[r]);
    }
  }
  std::vector<size_t> width(header.size());
  for (size_t c = 0; c < header.size(); ++c) width[c] = header[c].size();
  for (const auto& row : rows)
    for (size_t c = 0; c < row.size(); ++c) width[c] = std::max(width[c], row[c].size());
  std::string out;
  auto line = [&](const std::vector<std::string>& cells) {
    for (size_t c = 0; c < cells.size(); ++c) {
      out += cells[c];
      if (c + 1 < cells.size()) out += std::string(width[c] - cells[c].size() + 2, ' ');
    }
    while (!out.empty() && out.back() == ' ') out.pop_back();  // empty cells at the end
    out += '\n';
  };
  line(header);
  for (const auto& row : rows) line(row);
  return out;
}

std::string Rows(const std::vector<std::string>& header,
                 const std::vector<std::vector<std::string>>& rows, const std::string& format) {
  if (format == "table") return Table(header, rows);
  if (format == "csv") {
    std::string out;
    for (size_t c = 0; c < header.size(); ++c) out += (c ? "," : "") + CsvField(header[c]);
    out += "\n";
    for (const auto& row : rows) {
      for (size_t c = 0; c < row.size(); ++c) out += (c ? "," : "") + CsvField(row[c]);
      out += "\n";
    }
    return out;
  }
  OrderedJson array = OrderedJson::array();
  for (const auto& row : rows) {
    OrderedJson o = OrderedJson::object();
    for (size_t c = 0; c < header.size(); ++c) {
      const auto number = ParseDouble(row[c]);
      o[header[c]] = number ? OrderedJson(*number) : OrderedJson(row[c]);
    }
    array.push_back(std::move(o));
  }
  return array.dump(1) + "\n";
}

std::string ParamCell(const std::map<std::string, std::string>& fields, const std::string& name) {
  const auto it = fields.find(name);
  return it == fields.end() ? "-" : it->second;
}

}  // namespace mcsweep
