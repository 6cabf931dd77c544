/// \file csv.hpp
/// \brief CSV time series: a writer for long runs and a reader (for tests and post-processing).
///
/// Format (RFC 4180 with a header line): the first line names the columns, each following
/// line is one row with exactly one cell per column, separated by the delimiter (',' by
/// default), ended by '\n'. Column names carry their unit as a suffix by convention
/// (`time_s`, `step`, `wall0_stress_Pa`, `kinetic_energy_J`), so that a file is
/// self-describing. Numbers are written in their shortest exact form (io/number_format.hpp):
/// a double read back from the file has the same bits. Text cells containing the delimiter, a
/// quote or a line break are quoted, with quotes doubled.
///
/// The writer buffers rows in the stream and flushes on flush(), every `flush_every` rows if
/// set, and on destruction, so a crashed run loses at most the unflushed rows. Opened in
/// append mode on an existing file it checks that the header is the same and drops a
/// partially written last line, so a run resumed from a checkpoint (io/checkpoint.hpp) can
/// continue its time series; truncate_csv_after() removes the rows written after the
/// checkpoint was taken.
#ifndef LITHODEM_IO_CSV_HPP
#define LITHODEM_IO_CSV_HPP

#include <lithodem/core/error.hpp>
#include <lithodem/io/number_format.hpp>

#include <cerrno>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <iterator>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>
#include <vector>

namespace lithodem::io {

/// One cell of a CSV row: a floating-point number, an integer or a text.
class csv_cell {
 public:
  /// A floating-point cell (written in its shortest exact form).
  template <class T>
  requires std::is_floating_point_v<T> csv_cell(T v)
  noexcept
      : m_kind(kind::floating), m_double(static_cast<double>(v)) {}  // NOLINT: implicit by design
  /// An integer cell (written exactly).
  template <class T>
  requires(std::is_integral_v<T> && !std::is_same_v<T, bool> && std::is_signed_v<T>) csv_cell(T v)
  noexcept : m_kind(kind::signed_int), m_int(static_cast<std::int64_t>(v)) {}  // NOLINT
  /// An unsigned integer cell (written exactly).
  template <class T>
  requires(std::is_integral_v<T> && !std::is_same_v<T, bool> && std::is_unsigned_v<T>) csv_cell(T v)
  noexcept : m_kind(kind::unsigned_int), m_uint(static_cast<std::uint64_t>(v)) {}  // NOLINT
  /// A boolean cell, written as 0 or 1.
  csv_cell(bool v) noexcept : m_kind(kind::unsigned_int), m_uint(v ? 1u : 0u) {}  // NOLINT
  /// A text cell (quoted when needed).
  csv_cell(std::string_view s) : m_kind(kind::text), m_text(s) {}  // NOLINT
  /// A text cell (quoted when needed).
  csv_cell(const char* s) : m_kind(kind::text), m_text(s) {}  // NOLINT
  /// A text cell (quoted when needed).
  csv_cell(const std::string& s) : m_kind(kind::text), m_text(s) {}  // NOLINT

  /// Appends the cell's text to \p out.
  void append_to(std::string& out, char delimiter) const {
    switch (m_kind) {
      case kind::floating: append_number(out, m_double); break;
      case kind::signed_int: append_number(out, m_int); break;
      case kind::unsigned_int: append_number(out, m_uint); break;
      case kind::text: append_text(out, m_text, delimiter); break;
    }
  }

  /// Appends \p s, quoted if it contains the delimiter, a quote, a line break or leading or
  /// trailing blanks (which some readers would strip).
  static void append_text(std::string& out, std::string_view s, char delimiter) {
    const bool quote =
        s.find_first_of(std::string{delimiter, '"', '\n', '\r'}) != std::string_view::npos ||
        (!s.empty() && (s.front() == ' ' || s.back() == ' '));
    if (!quote) {
      out.append(s);
      return;
    }
    out.push_back('"');
    for (char c : s) {
      if (c == '"') out.push_back('"');
      out.push_back(c);
    }
    out.push_back('"');
  }

 private:
  enum class kind : std::uint8_t { floating, signed_int, unsigned_int, text };
  kind m_kind;
  double m_double = 0;
  std::int64_t m_int = 0;
  std::uint64_t m_uint = 0;
  std::string m_text;
};

/// Options of csv_writer.
struct csv_options {
  char delimiter = ',';         ///< cell separator (',' ';' or '\t' are usual)
  bool append = false;          ///< continue an existing file with the same header
  std::size_t flush_every = 0;  ///< flush after this many rows (0: only on flush() and close)
};

namespace detail {

inline std::string csv_errno_text() { return std::strerror(errno); }

// Splits one CSV record starting at text[pos]; advances pos past the record's line break.
// Handles quoted cells with doubled quotes and line breaks inside quotes. Returns false at
// end of input. Throws io_error for an unterminated quote.
inline bool csv_split_record(std::string_view text, std::size_t& pos, char delimiter,
                             std::vector<std::string>& cells, std::size_t& line,
                             std::string_view source) {
  cells.clear();
  if (pos >= text.size()) return false;
  const std::size_t start_line = line;
  std::string cell;
  bool in_quotes = false;
  bool was_quoted = false;
  while (pos < text.size()) {
    const char c = text[pos];
    if (in_quotes) {
      if (c == '"') {
        if (pos + 1 < text.size() && text[pos + 1] == '"') {
          cell.push_back('"');
          pos += 2;
          continue;
        }
        in_quotes = false;
        ++pos;
        continue;
      }
      if (c == '\n') ++line;
      cell.push_back(c);
      ++pos;
      continue;
    }
    if (c == '"' && cell.empty() && !was_quoted) {
      in_quotes = true;
      was_quoted = true;
      ++pos;
      continue;
    }
    if (c == delimiter) {
      cells.push_back(std::move(cell));
      cell.clear();
      was_quoted = false;
      ++pos;
      continue;
    }
    if (c == '\r' && pos + 1 < text.size() && text[pos + 1] == '\n') {
      ++pos;
      continue;
    }
    if (c == '\n') {
      ++pos;
      ++line;
      cells.push_back(std::move(cell));
      return true;
    }
    cell.push_back(c);
    ++pos;
  }
  if (in_quotes)
    throw io_error("lithodem: " + std::string(source) + ":" + std::to_string(start_line) +
                   ": unterminated quoted CSV cell");
  cells.push_back(std::move(cell));
  ++line;
  return true;
}

inline std::string csv_read_all(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in)
    throw io_error("lithodem: cannot open CSV file '" + path.string() +
                   "' for reading: " + csv_errno_text());
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

}  // namespace detail

/// Writes a CSV time series row by row.
class csv_writer {
 public:
  /// Creates (or, with options.append, continues) the file \p path with these columns.
  /// \throws invalid_parameter for an empty column list, an empty or duplicate column name or
  /// a name containing the delimiter, a quote or a line break.
  /// \throws io_error if the file cannot be opened, or (append) its header differs.
  csv_writer(const std::filesystem::path& path, std::vector<std::string> columns,
             csv_options options = {})
      : m_path(path), m_columns(std::move(columns)), m_options(options) {
    if (m_options.delimiter == '"' || m_options.delimiter == '\n' || m_options.delimiter == '\r')
      throw invalid_parameter("csv.delimiter", static_cast<double>(m_options.delimiter),
                              "a character other than a quote or a line break");
    if (m_columns.empty()) throw invalid_parameter("csv.columns.size", 0, ">= 1");
    for (std::size_t c = 0; c < m_columns.size(); ++c) {
      const std::string& name = m_columns[c];
      const std::string pname = "csv.columns[" + std::to_string(c) + "]";
      if (name.empty())
        throw invalid_parameter(pname + ".size", 0, ">= 1 (a column needs a name, e.g. time_s)");
      if (name.find_first_of(std::string{m_options.delimiter, '"', '\n', '\r'}) !=
          std::string::npos)
        throw invalid_parameter(pname + " ('" + name + "') position of a forbidden character",
                                static_cast<double>(name.find_first_of(
                                    std::string{m_options.delimiter, '"', '\n', '\r'})),
                                "none: a column name may not contain the delimiter, a quote or "
                                "a line break");
      for (std::size_t k = 0; k < c; ++k) {
        if (m_columns[k] == name)
          throw invalid_parameter(pname + " ('" + name + "') duplicates column",
                                  static_cast<double>(k), "unique column names");
      }
    }
    std::string header;
    for (std::size_t c = 0; c < m_columns.size(); ++c) {
      if (c) header.push_back(m_options.delimiter);
      header += m_columns[c];
    }
    bool write_header = true;
    if (m_options.append && std::filesystem::exists(path) && std::filesystem::file_size(path) > 0) {
      const std::string text = detail::csv_read_all(path);
      const std::size_t eol = text.find('\n');
      std::string first = text.substr(0, eol);
      if (!first.empty() && first.back() == '\r') first.pop_back();
      if (first != header)
        throw io_error("lithodem: cannot append to CSV file '" + path.string() +
                       "': its header is '" + first + "', this writer's is '" + header + "'");
      if (eol == std::string::npos) {
        // Only the header, without its line break: write it again, whole.
        std::filesystem::resize_file(path, 0);
      } else {
        // Drop a partially written last row (a run killed in the middle of a write).
        const std::size_t keep = text.back() == '\n' ? text.size() : text.rfind('\n') + 1;
        if (keep < text.size()) std::filesystem::resize_file(path, keep);
        std::size_t lines = 0;
        for (std::size_t k = 0; k < keep; ++k) lines += text[k] == '\n';
        m_rows = lines - 1;
        write_header = false;
      }
    }
    m_out.open(path, m_options.append ? std::ios::binary | std::ios::app
                                      : std::ios::binary | std::ios::trunc);
    if (!m_out)
      throw io_error("lithodem: cannot open CSV file '" + path.string() +
                     "' for writing: " + detail::csv_errno_text());
    if (write_header) {
      header.push_back('\n');
      m_out << header;
      m_out.flush();
      check_stream();
    }
  }

  csv_writer(const csv_writer&) = delete;
  csv_writer& operator=(const csv_writer&) = delete;
  csv_writer(csv_writer&&) = default;
  csv_writer& operator=(csv_writer&&) = default;
  /// Flushes the remaining rows.
  ~csv_writer() {
    if (m_out.is_open()) m_out.flush();
  }

  /// Appends one row, one cell per column: `w.row({sim.time(), sim.step_count(), stress})`.
  /// \throws invalid_parameter if the number of cells differs from the number of columns.
  /// \throws io_error if the write fails.
  void row(std::initializer_list<csv_cell> cells) { write_row(cells.begin(), cells.size()); }
  /// Appends one row of numbers.
  void row(std::span<const double> values) {
    m_line.clear();
    check_size(values.size());
    for (std::size_t c = 0; c < values.size(); ++c) {
      if (c) m_line.push_back(m_options.delimiter);
      append_number(m_line, values[c]);
    }
    emit();
  }
  /// Appends one row of cells.
  void row(const std::vector<csv_cell>& cells) { write_row(cells.data(), cells.size()); }

  /// Writes the buffered rows to the file.
  void flush() {
    m_out.flush();
    check_stream();
  }

  /// Column names.
  const std::vector<std::string>& columns() const noexcept { return m_columns; }
  /// Number of data rows in the file (rows found when appending included).
  std::size_t rows() const noexcept { return m_rows; }
  /// The file.
  const std::filesystem::path& path() const noexcept { return m_path; }

 private:
  void write_row(const csv_cell* cells, std::size_t n) {
    check_size(n);
    m_line.clear();
    for (std::size_t c = 0; c < n; ++c) {
      if (c) m_line.push_back(m_options.delimiter);
      cells[c].append_to(m_line, m_options.delimiter);
    }
    emit();
  }
  void check_size(std::size_t n) const {
    if (n != m_columns.size())
      throw invalid_parameter("csv row size (file '" + m_path.string() + "')",
                              static_cast<double>(n),
                              "== the number of columns (" + std::to_string(m_columns.size()) +
                                  ")");
  }
  void emit() {
    m_line.push_back('\n');
    m_out.write(m_line.data(), static_cast<std::streamsize>(m_line.size()));
    ++m_rows;
    if (m_options.flush_every > 0 && m_rows % m_options.flush_every == 0) m_out.flush();
    check_stream();
  }
  void check_stream() const {
    if (!m_out)
      throw io_error("lithodem: writing CSV file '" + m_path.string() +
                     "' failed: " + detail::csv_errno_text());
  }

  std::filesystem::path m_path;
  std::vector<std::string> m_columns;
  csv_options m_options;
  std::ofstream m_out;
  std::string m_line;  // reused row buffer: no allocation per row once it has grown
  std::size_t m_rows = 0;
};

/// A CSV file read into memory: column names and text cells.
class csv_table {
 public:
  /// A table with these columns and rows (rows must have one cell per column).
  csv_table(std::vector<std::string> columns, std::vector<std::vector<std::string>> cells,
            std::string source = "CSV")
      : m_columns(std::move(columns)), m_cells(std::move(cells)), m_source(std::move(source)) {}

  /// Column names.
  const std::vector<std::string>& columns() const noexcept { return m_columns; }
  /// Number of data rows.
  std::size_t rows() const noexcept { return m_cells.size(); }
  /// Text of cell (row, column).
  const std::string& text(std::size_t row, std::size_t column) const {
    return m_cells.at(row).at(column);
  }
  /// True if the table has a column of this name.
  bool has_column(std::string_view name) const noexcept {
    for (const auto& c : m_columns)
      if (c == name) return true;
    return false;
  }
  /// Index of a column. \throws io_error naming the available columns if there is none.
  std::size_t column_index(std::string_view name) const {
    for (std::size_t c = 0; c < m_columns.size(); ++c)
      if (m_columns[c] == name) return c;
    std::string list;
    for (const auto& c : m_columns) list += (list.empty() ? "" : ", ") + c;
    throw io_error("lithodem: " + m_source + " has no column '" + std::string(name) +
                   "' (columns: " + list + ")");
  }
  /// Cell (row, column) as a number. \throws io_error naming the data line and column if the
  /// cell is not a number.
  double number(std::size_t row, std::size_t column) const {
    const std::string& t = text(row, column);
    const auto v = parse_number<double>(t);
    if (!v)
      throw io_error("lithodem: " + m_source + ": data row " + std::to_string(row + 1) + " (line " +
                     std::to_string(row + 2) + "), column '" + m_columns[column] + "': '" + t +
                     "' is not a number");
    return *v;
  }
  /// A whole column as numbers.
  std::vector<double> column(std::string_view name) const {
    const std::size_t c = column_index(name);
    std::vector<double> out(rows());
    for (std::size_t r = 0; r < rows(); ++r) out[r] = number(r, c);
    return out;
  }

 private:
  std::vector<std::string> m_columns;
  std::vector<std::vector<std::string>> m_cells;
  std::string m_source;
};

/// Parses CSV text with a header line. \p source names the text in error messages.
/// \throws io_error for an empty text, a row whose cell count differs from the header's, or
/// an unterminated quote (with its line number).
inline csv_table parse_csv(std::string_view text, char delimiter = ',',
                           std::string_view source = "CSV text") {
  std::size_t pos = 0, line = 1;
  std::vector<std::string> header;
  if (!detail::csv_split_record(text, pos, delimiter, header, line, source))
    throw io_error("lithodem: " + std::string(source) + " is empty (no header line)");
  std::vector<std::vector<std::string>> rows;
  std::vector<std::string> cells;
  for (;;) {
    const std::size_t record_line = line;
    if (!detail::csv_split_record(text, pos, delimiter, cells, line, source)) break;
    if (cells.size() == 1 && cells[0].empty()) continue;  // blank line
    if (cells.size() != header.size())
      throw io_error("lithodem: " + std::string(source) + ":" + std::to_string(record_line) + ": " +
                     std::to_string(cells.size()) + " cells, the header has " +
                     std::to_string(header.size()));
    rows.push_back(cells);
  }
  return csv_table(std::move(header), std::move(rows), std::string(source));
}

/// Reads a CSV file with a header line. \throws io_error (see parse_csv()).
inline csv_table read_csv(const std::filesystem::path& path, char delimiter = ',') {
  return parse_csv(detail::csv_read_all(path), delimiter, "CSV file '" + path.string() + "'");
}

/// Removes every data row from the first one whose numeric cell in \p column is greater
/// than \p value (the rows a run wrote after the checkpoint it is resumed from), and a
/// partial last line. Returns the number of complete rows removed. \throws io_error if the file
/// cannot be read or written or has no such column.
inline std::size_t truncate_csv_after(const std::filesystem::path& path, std::string_view column,
                                      double value, char delimiter = ',') {
  const std::string text = detail::csv_read_all(path);
  const std::string source = "CSV file '" + path.string() + "'";
  std::size_t pos = 0, line = 1;
  std::vector<std::string> cells;
  if (!detail::csv_split_record(text, pos, delimiter, cells, line, source))
    throw io_error("lithodem: " + source + " is empty (no header line)");
  const csv_table header(cells, {}, source);
  const std::size_t col = header.column_index(column);
  std::size_t keep = pos;
  std::size_t removed = 0;
  bool cut = false;
  while (pos < text.size()) {
    const std::size_t record_start = pos;
    const std::size_t record_line = line;
    detail::csv_split_record(text, pos, delimiter, cells, line, source);
    const bool complete = text[pos - 1] == '\n';
    if (cells.size() == 1 && cells[0].empty()) {
      if (!cut) keep = pos;
      continue;
    }
    if (!complete) break;  // partial last line: dropped
    if (cut) {
      ++removed;
      continue;
    }
    if (col >= cells.size())
      throw io_error("lithodem: " + source + ":" + std::to_string(record_line) + ": too few cells");
    const auto v = parse_number<double>(cells[col]);
    if (!v)
      throw io_error("lithodem: " + source + ":" + std::to_string(record_line) + ": '" +
                     cells[col] + "' in column '" + std::string(column) + "' is not a number");
    if (*v > value) {
      cut = true;
      keep = record_start;
      ++removed;
      continue;
    }
    keep = pos;
  }
  std::filesystem::resize_file(path, keep);
  return removed;
}

}  // namespace lithodem::io

#endif
