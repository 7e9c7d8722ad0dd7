// tests/csv_table.hpp -- reads the reference CSVs (lines starting with '#' are notes).
#pragma once

#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace granlab::test {

struct CsvTable {
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;

  static CsvTable read(const std::string& path) {
    std::ifstream in(path);
    if (!in) throw std::runtime_error("cannot open " + path);
    CsvTable t;
    std::string line;
    while (std::getline(in, line)) {
      if (line.empty() || line[0] == '#') continue;
      std::vector<std::string> fields;
      std::string field;
      bool quoted = false;
      for (char c : line) {
        if (c == '"') quoted = !quoted;
        else if (c == ',' && !quoted) {
          fields.push_back(field);
          field.clear();
        } else field += c;
      }
      fields.push_back(field);
      if (t.header.empty()) t.header = fields;
      else t.rows.push_back(fields);
    }
    return t;
  }
  size_t column(const std::string& name) const {
    for (size_t i = 0; i < header.size(); ++i)
      if (header[i] == name) return i;
    throw std::runtime_error("no column " + name);
  }
  // the leading number of a field ("0.35 (irrelevant)" reads 0.35)
  double number(size_t row, const std::string& col) const {
    return std::strtod(rows.at(row).at(column(col)).c_str(), nullptr);
  }
  const std::string& text(size_t row, const std::string& col) const { return rows.at(row).at(column(col)); }
};

inline std::string data_file(const std::string& name) { return std::string(GRANLAB_TEST_DATA) + "/" + name; }

}  // namespace granlab::test
