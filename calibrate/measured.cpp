// calibrate/measured.cpp -- see measured.hpp.
#include "measured.hpp"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cstdio>
#include <fstream>
#include <optional>
#include <sstream>

namespace granlab {

namespace {

std::string trim(const std::string& s) {
  const size_t a = s.find_first_not_of(" \t\r"), b = s.find_last_not_of(" \t\r");
  return a == std::string::npos ? std::string() : s.substr(a, b - a + 1);
}

// The cells of a CSV line (RFC 4180): a cell in double quotes may hold commas, and a
// doubled quote inside it is one quote; cells are trimmed of blanks outside the quotes.
std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> cells(1);
  bool quoted = false, was_quoted = false;
  std::string* cell = &cells.back();
  for (size_t k = 0; k < line.size(); ++k) {
    const char ch = line[k];
    if (quoted) {
      if (ch != '"') *cell += ch;
      else if (k + 1 < line.size() && line[k + 1] == '"') *cell += '"', ++k;
      else quoted = false;
    } else if (ch == '"' && trim(*cell).empty() && !was_quoted) {
      quoted = was_quoted = true, cell->clear();
    } else if (ch == ',') {
      if (!was_quoted) *cell = trim(*cell);
      cells.emplace_back(), cell = &cells.back(), was_quoted = false;
    } else if (!was_quoted || (ch != ' ' && ch != '\t' && ch != '\r')) {
      *cell += ch;
    }
  }
  if (!was_quoted) *cell = trim(*cell);
  return cells;
}

bool same_name(const std::string& a, const std::string& b) {
  return a.size() == b.size() && std::equal(a.begin(), a.end(), b.begin(), [](char x, char y) {
           return std::tolower(static_cast<unsigned char>(x)) == std::tolower(static_cast<unsigned char>(y));
         });
}

bool starts_with_name(const std::string& s, const std::string& prefix) {
  return s.size() >= prefix.size() && same_name(s.substr(0, prefix.size()), prefix);
}

// A CSV table: its header and rows, with the line number of each row.
struct Table {
  std::string file;
  std::vector<std::string> header;
  std::vector<std::pair<long, std::vector<std::string>>> rows;
  long header_line = 0;

  // the column whose name is `base` followed by a unit suffix; the factor to SI.
  struct Column {
    int index = -1;
    double to_si = 1;
  };
  std::optional<Column> find(const std::string& name) const {
    for (size_t k = 0; k < header.size(); ++k)
      if (same_name(header[k], name)) return Column{static_cast<int>(k), 1};
    return std::nullopt;
  }
  std::optional<Column> stress(const std::string& base, bool required) const {
    for (size_t k = 0; k < header.size(); ++k) {
      if (!starts_with_name(header[k], base + "_")) continue;
      const std::string unit = header[k].substr(base.size() + 1);
      if (same_name(unit, "kPa")) return Column{static_cast<int>(k), 1e3};
      if (same_name(unit, "MPa")) return Column{static_cast<int>(k), 1e6};
      if (same_name(unit, "Pa")) return Column{static_cast<int>(k), 1};
      throw DataError(file, header_line, "column " + header[k] + ": unknown stress unit \"" + unit + "\" (expected " +
                                             base + "_kPa, " + base + "_MPa or " + base + "_Pa)");
    }
    if (required) throw DataError(file, header_line, "no column " + base + "_kPa (or _MPa, _Pa)");
    return std::nullopt;
  }
  Column percent(const std::string& base) const {
    if (auto c = find(base + "_pct")) return {c->index, 0.01};
    for (const std::string& h : header)
      if (starts_with_name(h, base))
        throw DataError(file, header_line, "column " + h + ": expected " + base + "_pct (percent)");
    throw DataError(file, header_line, "no column " + base + "_pct");
  }
  Column required(const std::string& name) const {
    if (auto c = find(name)) return *c;
    // a header read as one cell that holds the names: another separator than the format's
    if (header.size() == 1)
      for (const char* sep : {";", "\t"})
        if (header[0].find(sep) != std::string::npos)
          throw DataError(file, header_line, "no column " + name + ": the header is one cell separated by " +
                                                 (sep[0] == ';' ? "semicolons" : "tabs") +
                                                 "; the format is comma-separated (with a decimal point)");
    throw DataError(file, header_line, "no column " + name);
  }
  double number(const std::pair<long, std::vector<std::string>>& row, const Column& c) const {
    if (c.index >= static_cast<int>(row.second.size()))
      throw DataError(file, row.first, "the row has no column " + header[c.index]);
    const std::string& cell = row.second[c.index];
    const std::string s = cell.size() > 1 && cell[0] == '+' ? cell.substr(1) : cell;  // from_chars takes no '+'
    double v = 0;
    const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
    if (ec != std::errc() || end != s.data() + s.size() || !std::isfinite(v))
      throw DataError(file, row.first, header[c.index] + ": expected a number, found \"" + cell + "\"");
    return v * c.to_si;
  }
};

Table read_table(const std::string& file) {
  std::ifstream in(file);
  if (!in) throw DataError(file, 0, "cannot open the file");
  Table t;
  t.file = file;
  std::string line;
  long n = 0;
  while (std::getline(in, line)) {
    ++n;
    if (n == 1 && line.rfind("\xEF\xBB\xBF", 0) == 0) line.erase(0, 3);  // a UTF-8 byte order mark
    const std::string s = trim(line);
    if (s.empty() || s[0] == '#') continue;
    std::vector<std::string> cells = split(s);
    // a row of empty cells (",,,," as spreadsheets write below a table) holds nothing
    if (std::all_of(cells.begin(), cells.end(), [](const std::string& c) { return c.empty(); })) continue;
    if (t.header.empty()) {
      t.header = std::move(cells);
      t.header_line = n;
    } else {
      t.rows.emplace_back(n, std::move(cells));
    }
  }
  if (t.header.empty()) throw DataError(file, 0, "no header line");
  if (t.rows.empty()) throw DataError(file, t.header_line, "no data rows");
  return t;
}

}  // namespace

std::map<std::string, MeasuredTest> read_measured(const std::vector<std::string>& curve_files,
                                                  const std::string& programme_file, EpsVSign sign) {
  std::map<std::string, MeasuredTest> tests;
  std::map<std::string, std::string> file_of;
  for (const std::string& file : curve_files) {
    const Table t = read_table(file);
    const Table::Column id = t.required("test_id"), ea = t.percent("eps_a"), ev = t.percent("eps_v");
    const Table::Column sr = *t.stress("sigma_r", true), sv = *t.stress("sigma_v", true);
    const std::optional<Table::Column> s2 = t.stress("sigma_2", false);
    std::string last;
    for (const auto& row : t.rows) {
      if (id.index >= static_cast<int>(row.second.size()) || row.second[id.index].empty())
        throw DataError(file, row.first, "no test_id");
      const std::string name = row.second[id.index];
      if (name != last) {
        if (file_of.count(name))
          throw DataError(file, row.first, "test " + name + " appears again (first in " + file_of[name] + "): rows of a test stand together");
        file_of[name] = file;
        tests[name].id = name;
        last = name;
      }
      MeasuredTest& m = tests[name];
      TriaxialCurve& c = m.curve;
      const double e = t.number(row, ea), v = t.number(row, ev);
      const double s1 = t.number(row, sv), s3 = t.number(row, sr), s2v = s2 ? t.number(row, *s2) : NAN;
      if (!(s3 > 0) || !(s1 > 0)) throw DataError(file, row.first, "effective stresses must be positive (compression positive)");
      if (!c.eps_a.empty() && e < c.eps_a.back()) {  // below the envelope: unloading, or jitter
        if (m.rows_left_out++ == 0) m.left_out_file = file, m.left_out_line = row.first;
        continue;
      }
      c.eps_a.push_back(e);
      c.eps_v.push_back(sign == EpsVSign::dilation_positive ? v : -v);
      c.sigma1.push_back(s1);
      c.sigma3.push_back(s3);
      if (s2) c.sigma2.push_back(s2v);
    }
  }
  for (const auto& [name, m] : tests)
    if (2 * m.rows_left_out >= static_cast<int>(m.curve.eps_a.size()) + m.rows_left_out)
      throw DataError(m.left_out_file, m.left_out_line,
                      "eps_a_pct runs backwards in test " + name + " over half its rows or more (monotonic loading expected; "
                      "fewer rows below an earlier strain are left out as unloading or jitter)");
  const Table p = read_table(programme_file);
  const Table::Column id = p.required("test_id"), e0 = p.required("e0");
  const Table::Column s0 = *p.stress("sigma_r0", true);
  const std::optional<Table::Column> dr = p.find("Dr0_pct");
  std::map<std::string, long> in_programme;  // a test's programme line
  for (const auto& row : p.rows) {
    if (id.index >= static_cast<int>(row.second.size()) || row.second[id.index].empty())
      throw DataError(programme_file, row.first, "no test_id");
    const std::string name = row.second[id.index];
    if (in_programme.count(name))
      throw DataError(programme_file, row.first,
                      "test " + name + " has a second programme row (the first on line " + std::to_string(in_programme[name]) + ")");
    in_programme[name] = row.first;
    auto it = tests.find(name);
    if (it == tests.end()) continue;  // a programme may list more tests than the curves hold
    it->second.sigma3_0 = p.number(row, s0);
    it->second.e0 = p.number(row, e0);
    if (dr) it->second.relative_density = p.number(row, *dr) / 100;
    if (!(it->second.sigma3_0 > 0)) throw DataError(programme_file, row.first, "sigma_r0 must be positive");
    if (!(it->second.e0 > 0)) throw DataError(programme_file, row.first, "e0 must be positive");
  }
  for (const auto& [name, t] : tests)
    if (!in_programme.count(name))
      throw DataError(programme_file, 0, "test " + name + " (in " + file_of[name] + ") has no programme row");
  return tests;
}

std::vector<std::string> measured_notes(const std::map<std::string, MeasuredTest>& tests) {
  std::vector<std::string> notes;
  for (const auto& [name, t] : tests)
    if (t.rows_left_out > 0)
      notes.push_back("test " + name + ": " + std::to_string(t.rows_left_out) + " row(s) with eps_a below an earlier row's left out (the first at " +
                      t.left_out_file + ":" + std::to_string(t.left_out_line) + "); the loading envelope of its " + std::to_string(t.curve.eps_a.size()) +
                      " other rows is compared");
  return notes;
}

std::string start_transient_note(const std::string& id, const TriaxialCurve& measured, double transit, double ramp,
                                 double max_strain) {
  const double within = 2 * transit;
  if (!(transit > 0) || ramp >= within) return {};
  int n = 0;
  for (double e : measured.eps_a) n += e > 0 && e <= std::min(within, max_strain);
  if (n == 0) return {};
  char buf[96];
  std::snprintf(buf, sizeof buf, "eps_a <= %.3g %%, a stress wave crossing the specimen once per %.2g %%", 100 * within,
                100 * transit);
  return "test " + id + ": " + std::to_string(n) + " of its readings lie within two wave transits of the model's shear start (" +
         buf + "): there the model's curve is the platens' start, not the material's response; a slower shear or a start "
         "ramped over them (the shear's ramp_strain) moves it below those readings";
}

}  // namespace granlab
