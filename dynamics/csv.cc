#include "dynamics/csv.h"

#include <cerrno>
#include <cmath>
#include <cstdlib>

namespace trowel::dynamics {
namespace {

std::string Trim(const std::string& s) {
  const auto first = s.find_first_not_of(" \t\r");
  if (first == std::string::npos) return "";
  const auto last = s.find_last_not_of(" \t\r");
  return s.substr(first, last - first + 1);
}

std::vector<std::string> SplitFields(const std::string& line) {
  std::vector<std::string> fields;
  size_t begin = 0;
  while (true) {
    const size_t comma = line.find(',', begin);
    fields.push_back(
        Trim(line.substr(begin, comma == std::string::npos ? std::string::npos : comma - begin)));
    if (comma == std::string::npos) break;
    begin = comma + 1;
  }
  return fields;
}

}  // namespace

int CsvTable::Column(const std::string& name) const {
  for (size_t i = 0; i < header.size(); ++i)
    if (header[i] == name) return static_cast<int>(i);
  return -1;
}

std::optional<CsvTable> ParseCsv(const std::string& text, const std::string& source,
                                 std::string* error) {
  CsvTable table;
  table.source = source;
  size_t begin = 0;
  int line_number = 0;
  bool have_header = false;
  while (begin < text.size()) {
    size_t end = text.find('\n', begin);
    if (end == std::string::npos) end = text.size();
    const std::string line = text.substr(begin, end - begin);
    begin = end + 1;
    ++line_number;
    if (Trim(line).empty()) continue;
    std::vector<std::string> fields = SplitFields(line);
    if (!have_header) {
      for (size_t i = 0; i < fields.size(); ++i) {
        if (fields[i].empty()) {
          if (error)
            *error = source + " line " + std::to_string(line_number) +
                     ": empty column name in the header";
          return std::nullopt;
        }
        for (size_t j = 0; j < i; ++j) {
          if (fields[j] == fields[i]) {
            if (error)
              *error = source + " line " + std::to_string(line_number) + ": column " + fields[i] +
                       " appears twice in the header";
            return std::nullopt;
          }
        }
      }
      table.header = std::move(fields);
      have_header = true;
      continue;
    }
    if (fields.size() != table.header.size()) {
      if (error)
        *error = source + " line " + std::to_string(line_number) + ": " +
                 std::to_string(fields.size()) + " fields, but the header has " +
                 std::to_string(table.header.size());
      return std::nullopt;
    }
    table.rows.push_back({line_number, std::move(fields)});
  }
  if (!have_header) {
    if (error) *error = source + ": empty file (no header row)";
    return std::nullopt;
  }
  return table;
}

bool CsvNumber(const CsvTable& table, const CsvRow& row, int column, double* value,
               std::string* error) {
  const std::string& field = row.fields[static_cast<size_t>(column)];
  const std::string where = table.source + " line " + std::to_string(row.line) + ", column " +
                            table.header[static_cast<size_t>(column)] + ": ";
  if (field.empty()) {
    if (error) *error = where + "empty field";
    return false;
  }
  char* end = nullptr;
  errno = 0;
  const double v = std::strtod(field.c_str(), &end);
  if (end != field.c_str() + field.size()) {
    if (error) *error = where + "'" + field + "' is not a number";
    return false;
  }
  if (!std::isfinite(v) || errno == ERANGE) {
    if (error) *error = where + "'" + field + "' is not a finite number";
    return false;
  }
  *value = v;
  return true;
}

int RequireCsvColumn(const CsvTable& table, const std::string& name, std::string* error) {
  const int column = table.Column(name);
  if (column < 0 && error) *error = table.source + ": missing column " + name;
  return column;
}

}  // namespace trowel::dynamics
