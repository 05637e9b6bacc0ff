#include "world/numeric_csv.hpp"

#include <cmath>
#include <fstream>
#include <optional>
#include <string_view>

#include "error.hpp"
#include "numbers.hpp"

namespace uampc {

namespace {

std::vector<std::string_view> split(std::string_view line) {
  std::vector<std::string_view> fields;
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = line.find(',', start);
    if (comma == std::string_view::npos) {
      fields.push_back(line.substr(start));
      return fields;
    }
    fields.push_back(line.substr(start, comma - start));
    start = comma + 1;
  }
}

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
  return s;
}

}  // namespace

std::vector<std::vector<double>> read_numeric_csv(const std::filesystem::path& file,
                                                  const std::string& header,
                                                  const std::string& what) {
  const std::string name = file.string();
  std::ifstream in(file, std::ios::binary);
  if (!in) throw usage_error("{}: cannot open {} file", name, what);

  const std::vector<std::string_view> columns = split(header);
  std::vector<std::vector<double>> rows;
  std::string line;
  int line_no = 0;
  while (std::getline(in, line)) {
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();  // CRLF files
    if (line_no == 1) {
      if (line != header) {
        throw usage_error("{}:1: expected the {} header '{}', got '{}'", name, what, header,
                          line);
      }
      continue;
    }
    if (trim(line).empty()) throw usage_error("{}:{}: empty line", name, line_no);
    const std::vector<std::string_view> fields = split(line);
    if (fields.size() != columns.size()) {
      throw usage_error("{}:{}: expected {} fields ({}), got {}", name, line_no, columns.size(),
                        header, fields.size());
    }
    const long expected_t = static_cast<long>(rows.size());
    std::vector<double> row(columns.size() - 1);
    for (std::size_t i = 0; i < fields.size(); ++i) {
      const std::string_view field = trim(fields[i]);
      const std::optional<double> parsed = parse_real(field);
      if (!parsed) {
        throw usage_error("{}:{}: {} must be a number, got '{}'", name, line_no, columns[i],
                          field);
      }
      const double v = *parsed;
      if (!std::isfinite(v)) {
        throw usage_error("{}:{}: {} must be finite, got '{}'", name, line_no, columns[i], field);
      }
      if (i == 0) {
        if (v != static_cast<double>(expected_t)) {
          throw usage_error("{}:{}: t must be {} (rows are numbered 0, 1, 2, ...), got '{}'",
                            name, line_no, expected_t, field);
        }
      } else {
        row[i - 1] = v;
      }
    }
    rows.push_back(std::move(row));
  }
  if (line_no == 0) throw usage_error("{}:1: empty file, expected the {} header '{}'", name, what, header);
  if (rows.empty()) throw usage_error("{}:{}: no data rows after the header", name, line_no);
  return rows;
}

}  // namespace uampc
