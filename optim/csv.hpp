#pragma once
// CSV (RFC 4180) for every reader in the project: campaign tables (final.csv, history.csv), the
// analyzer's input and recorded trajectories. One tokenizer (CsvReader, streaming: a record at a
// time, so a long trajectory is never held as strings), a whole-table reader on top (CsvTable), the
// number parsing and the quoting of written fields.
#include <cstddef>
#include <iosfwd>
#include <optional>
#include <string>
#include <vector>

namespace nw::optim {

/// Records of an RFC 4180 stream: quoted fields may hold commas, doubled quotes and line breaks;
/// CRLF and LF line ends are both accepted; blank lines are skipped; a leading UTF-8 byte-order mark
/// is dropped. Malformed input (unterminated quote, stray quote) throws std::invalid_argument
/// naming the source and line.
class CsvReader {
 public:
  CsvReader(std::istream& in, std::string source);
  /// The next record into `fields`; false at the end of the stream.
  bool next(std::vector<std::string>& fields);
  /// File line where the last record started (1-based).
  std::size_t record_line() const { return record_line_; }
  const std::string& source() const { return source_; }

 private:
  std::istream& in_;
  std::string source_;
  std::size_t line_ = 1, record_line_ = 1;
};

/// A number cell: surrounding blanks and a leading '+' are allowed. Finite numbers only, unless
/// `allow_missing`: then an empty cell or nan reads as NaN and inf/-inf as infinities. nullopt if
/// the cell is not a number.
std::optional<double> parse_csv_number(const std::string& cell, bool allow_missing = false);

/// A whole table: one header row, then rows of the same width.
struct CsvTable {
  std::string source = "<stream>";  // file name, for messages
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
  std::vector<std::size_t> row_line;  // file line where each data row starts

  /// Index of a column; throws std::invalid_argument listing the available columns.
  std::size_t column(const std::string& name) const;
  /// A column parsed as finite doubles; throws std::invalid_argument naming the row (1-based data
  /// row and file line) and the cell on a non-numeric or non-finite cell.
  std::vector<double> numeric_column(const std::string& name) const;
};

/// Throws std::invalid_argument on a malformed table (unterminated quote, ragged row, empty or
/// duplicate header name), naming the source and line.
CsvTable read_csv(std::istream& in, const std::string& source = "<stream>");
/// Throws std::runtime_error if the file cannot be opened.
CsvTable read_csv_file(const std::string& path);

/// Header checks shared by the readers: no empty and no duplicate names (std::invalid_argument).
void check_csv_header(const std::vector<std::string>& header, const std::string& source);

/// RFC 4180 quoting: quotes a field that holds a comma, quote, CR or LF.
std::string csv_field(const std::string& text);

}  // namespace nw::optim
