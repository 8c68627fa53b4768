#pragma once
// Reads a numeric CSV with a header line into rows of doubles.
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace qservo::test {

struct Csv {
  std::vector<std::string> header;
  std::vector<std::vector<double>> rows;
};

inline Csv parse_csv(std::istream& in) {
  Csv csv;
  std::string line, cell;
  if (std::getline(in, line)) {
    std::stringstream ss(line);
    while (std::getline(ss, cell, ',')) csv.header.push_back(cell);
  }
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    std::stringstream ss(line);
    std::vector<double> row;
    while (std::getline(ss, cell, ',')) row.push_back(std::stod(cell));
    csv.rows.push_back(std::move(row));
  }
  return csv;
}

inline Csv read_csv_file(const std::string& path) {
  std::ifstream in(path);
  return parse_csv(in);
}

inline Csv parse_csv_text(const std::string& text) {
  std::istringstream in(text);
  return parse_csv(in);
}

}  // namespace qservo::test
