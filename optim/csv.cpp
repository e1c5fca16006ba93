#include "optim/csv.hpp"

#include <charconv>
#include <cmath>
#include <fstream>
#include <istream>
#include <limits>
#include <stdexcept>

#include <fmt/format.h>

namespace nw::optim {

CsvReader::CsvReader(std::istream& in, std::string source) : in_(in), source_(std::move(source)) {
  // UTF-8 byte-order mark.
  if (in_.peek() == 0xEF) {
    char bom[3];
    in_.read(bom, 3);
    if (!(in_.gcount() == 3 && static_cast<unsigned char>(bom[1]) == 0xBB && static_cast<unsigned char>(bom[2]) == 0xBF)) {
      in_.clear();
      in_.seekg(0);
    }
  }
}

bool CsvReader::next(std::vector<std::string>& fields) {
  fields.clear();
  std::string field;
  bool quoted_field = false;  // the current field was quoted (so an empty record is not blank)
  bool any = false;           // a character of this record was read
  auto fail = [&](const std::string& what) {
    throw std::invalid_argument(fmt::format("{}: line {}: {}", source_, line_, what));
  };
  std::streambuf& sb = *in_.rdbuf();
  record_line_ = line_;
  for (;;) {
    const int c = sb.sbumpc();
    if (c == std::char_traits<char>::eof()) {
      if (!any) return false;
      fields.push_back(std::move(field));
      return true;
    }
    const char ch = static_cast<char>(c);
    if (ch == '"' && field.empty() && !quoted_field) {
      // Quoted field: up to the closing quote; "" is a literal quote.
      quoted_field = any = true;
      for (;;) {
        const int q = sb.sbumpc();
        if (q == std::char_traits<char>::eof()) fail("unterminated quoted field");
        if (q == '"') {
          if (sb.sgetc() == '"') {
            sb.sbumpc();
            field += '"';
            continue;
          }
          break;
        }
        if (q == '\n') ++line_;
        field += static_cast<char>(q);
      }
      const int after = sb.sgetc();
      if (after != std::char_traits<char>::eof() && after != ',' && after != '\n' && after != '\r')
        fail("unexpected character after a closing quote");
    } else if (ch == ',') {
      fields.push_back(std::move(field));
      field.clear();
      quoted_field = false;
      any = true;
    } else if (ch == '\r' || ch == '\n') {
      if (ch == '\r' && sb.sgetc() == '\n') sb.sbumpc();
      ++line_;
      const bool blank = fields.empty() && field.empty() && !quoted_field;
      if (blank) {  // skip blank lines
        any = false;
        record_line_ = line_;
        continue;
      }
      fields.push_back(std::move(field));
      return true;
    } else if (ch == '"') {
      fail("quote inside an unquoted field (quote the whole field and double the quote)");
    } else {
      if (quoted_field) fail("unexpected character after a closing quote");
      field += ch;
      any = true;
    }
  }
}

std::optional<double> parse_csv_number(const std::string& cell, bool allow_missing) {
  std::size_t a = 0, b = cell.size();
  while (a < b && (cell[a] == ' ' || cell[a] == '\t')) ++a;
  while (b > a && (cell[b - 1] == ' ' || cell[b - 1] == '\t')) --b;
  std::string t = cell.substr(a, b - a);
  if (allow_missing) {
    if (t.empty() || t == "nan" || t == "NaN" || t == "-nan") return std::numeric_limits<double>::quiet_NaN();
    if (t == "inf" || t == "+inf") return HUGE_VAL;
    if (t == "-inf") return -HUGE_VAL;
  }
  if (!t.empty() && t[0] == '+') t.erase(0, 1);
  if (t.empty()) return std::nullopt;
  double v = 0;
  const char* end = t.data() + t.size();
  auto [ptr, ec] = std::from_chars(t.data(), end, v, std::chars_format::general);
  if (ec != std::errc() || ptr != end || !std::isfinite(v)) return std::nullopt;
  return v;
}

std::size_t CsvTable::column(const std::string& name) const {
  for (std::size_t c = 0; c < header.size(); ++c) {
    if (header[c] == name) return c;
  }
  std::string list;
  for (const auto& h : header) list += (list.empty() ? "" : ", ") + h;
  throw std::invalid_argument(fmt::format("{}: no column '{}' (columns: {})", source, name, list));
}

std::vector<double> CsvTable::numeric_column(const std::string& name) const {
  const std::size_t c = column(name);
  std::vector<double> out(rows.size());
  for (std::size_t r = 0; r < rows.size(); ++r) {
    const auto v = parse_csv_number(rows[r][c]);
    if (!v)
      throw std::invalid_argument(fmt::format("{}: line {} (data row {}), column '{}': '{}' is not a finite number",
                                              source, r < row_line.size() ? row_line[r] : 0, r + 1, name, rows[r][c]));
    out[r] = *v;
  }
  return out;
}

void check_csv_header(const std::vector<std::string>& header, const std::string& source) {
  if (header.empty()) throw std::invalid_argument(source + ": empty file (no header row)");
  for (std::size_t c = 0; c < header.size(); ++c) {
    if (header[c].empty()) throw std::invalid_argument(fmt::format("{}: header column {} has no name", source, c + 1));
    for (std::size_t d = 0; d < c; ++d)
      if (header[d] == header[c])
        throw std::invalid_argument(fmt::format("{}: duplicate header column '{}'", source, header[c]));
  }
}

CsvTable read_csv(std::istream& in, const std::string& source) {
  CsvTable table;
  table.source = source;
  CsvReader reader(in, source);
  std::vector<std::string> record;
  if (reader.next(record)) table.header = record;
  check_csv_header(table.header, source);
  while (reader.next(record)) {
    if (record.size() != table.header.size())
      throw std::invalid_argument(fmt::format("{}: line {}: {} fields, the header has {}", source,
                                              reader.record_line(), record.size(), table.header.size()));
    table.rows.push_back(record);
    table.row_line.push_back(reader.record_line());
  }
  return table;
}

CsvTable read_csv_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(fmt::format("cannot open '{}' for reading", path));
  return read_csv(in, path);
}

std::string csv_field(const std::string& text) {
  if (text.find_first_of(",\"\r\n") == std::string::npos) return text;
  std::string out = "\"";
  for (char c : text) {
    if (c == '"') out += '"';
    out += c;
  }
  return out + "\"";
}

}  // namespace nw::optim
