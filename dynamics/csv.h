// A small reader for the comma-separated files this project exchanges (calibration logs,
// command schedules): a header row of column names, then rows of fields. No quoting: the files
// hold numbers only. Errors name the source and the line, so a crew can find the bad row.
#pragma once

#include <optional>
#include <string>
#include <vector>

namespace trowel::dynamics {

struct CsvRow {
  int line = 0;  // 1-based line number in the source
  std::vector<std::string> fields;
};

struct CsvTable {
  std::string source;  // file name, for messages
  std::vector<std::string> header;
  std::vector<CsvRow> rows;

  // Index of a column by name, or -1.
  int Column(const std::string& name) const;
};

// Parses CSV text. Blank lines are skipped; a row whose field count differs from the header's is
// an error. Returns nullopt with "<source> line N: ..." in *error.
std::optional<CsvTable> ParseCsv(const std::string& text, const std::string& source,
                                 std::string* error);

// Reads field `column` of a row as a finite number; on failure writes
// "<source> line N, column <name>: ..." to *error and returns false.
bool CsvNumber(const CsvTable& table, const CsvRow& row, int column, double* value,
               std::string* error);

// The index of a column that must be present, or -1 with "<source>: missing column <name>".
int RequireCsvColumn(const CsvTable& table, const std::string& name, std::string* error);

}  // namespace trowel::dynamics
