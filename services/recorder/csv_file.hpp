// The recorder's output files: one CSV per topic that survives restarts and kill -9.
//
// - Never truncates earlier rows: an existing file is resumed (appended to) when its header is
//   this recorder's; another header is a CsvFormatError (nothing is written to that file).
// - Whole lines only: every row is formatted into one buffer and handed to the kernel with one
//   write(2) on an O_APPEND descriptor, so a killed recorder leaves complete rows (or none).
// - A trailing partial line (a file not ending in '\n', e.g. from an older recorder) is cut off on
//   resume; dropped_bytes() says how much.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>

namespace ecoflight::recorder {

/// The file exists with a header this recorder does not write: refuse rather than mix formats.
class CsvFormatError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class CsvFile {
 public:
  /// Opens (creating) `path`; `header` is the first line without '\n'. Throws CsvFormatError on a
  /// foreign header, std::runtime_error when the file cannot be opened, read or truncated.
  CsvFile(std::filesystem::path path, std::string header);
  ~CsvFile();
  CsvFile(const CsvFile&) = delete;
  CsvFile& operator=(const CsvFile&) = delete;

  /// Appends one complete line (`line` must end with '\n' and contain no other). False (and
  /// error() set) when the write failed; the file then holds the line entirely or not at all,
  /// except when the disk filled in the middle (the next resume cuts that partial line).
  bool append(std::string_view line);

  const std::filesystem::path& path() const { return path_; }
  /// True when the file existed with rows (or a header) before this process opened it.
  bool resumed() const { return resumed_; }
  /// Bytes of a trailing partial line cut off on open.
  std::uint64_t dropped_bytes() const { return dropped_bytes_; }
  /// The last complete data row found on open (without '\n'), if any.
  const std::optional<std::string>& last_row() const { return last_row_; }
  /// The first field of last_row() as an unsigned integer (the step of the step-keyed files).
  std::optional<std::uint64_t> last_row_first_u64() const;
  /// The last field of last_row() as an unsigned integer.
  std::optional<std::uint64_t> last_row_last_u64() const;
  const std::string& error() const { return error_; }

 private:
  std::filesystem::path path_;
  std::string header_;
  int fd_ = -1;
  bool resumed_ = false;
  std::uint64_t dropped_bytes_ = 0;
  std::optional<std::string> last_row_;
  std::string error_;
};

/// Appends `field` to `row` as one CSV field: quoted, quotes doubled, CR/LF replaced by spaces (a
/// free-text detail can never break a line).
void append_quoted(std::string& row, std::string_view field);

}  // namespace ecoflight::recorder
