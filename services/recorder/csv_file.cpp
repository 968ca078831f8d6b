#include "csv_file.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <charconv>
#include <cstring>

namespace ecoflight::recorder {

namespace {

constexpr std::uint64_t kTailChunk = 64 * 1024;  // longer than any row

std::string sys_error(const std::string& what, const std::filesystem::path& p) {
  return "cannot " + what + " " + p.string() + ": " + std::strerror(errno);
}

std::string read_at(int fd, std::uint64_t offset, std::uint64_t n, const std::filesystem::path& p) {
  std::string buf(n, '\0');
  std::uint64_t got = 0;
  while (got < n) {
    const ssize_t r = ::pread(fd, buf.data() + got, n - got, static_cast<off_t>(offset + got));
    if (r < 0 && errno == EINTR) continue;
    if (r < 0) throw std::runtime_error(sys_error("read", p));
    if (r == 0) break;
    got += static_cast<std::uint64_t>(r);
  }
  buf.resize(got);
  return buf;
}

std::string shorten(std::string_view s, std::size_t n = 60) {
  std::string out(s.substr(0, std::min(s.size(), n)));
  for (char& c : out)
    if (c == '\n' || c == '\r') c = ' ';
  return s.size() > n ? out + "..." : out;
}

std::optional<std::uint64_t> to_u64(std::string_view s) {
  std::uint64_t v = 0;
  const auto r = std::from_chars(s.data(), s.data() + s.size(), v);
  if (r.ec != std::errc() || r.ptr != s.data() + s.size()) return std::nullopt;
  return v;
}

}  // namespace

CsvFile::CsvFile(std::filesystem::path path, std::string header) : path_(std::move(path)), header_(std::move(header)) {
  fd_ = ::open(path_.c_str(), O_RDWR | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
  if (fd_ < 0) throw std::runtime_error(sys_error("open", path_));
  try {
    struct stat st {};
    if (::fstat(fd_, &st) != 0) throw std::runtime_error(sys_error("stat", path_));
    std::uint64_t size = static_cast<std::uint64_t>(st.st_size);
    const std::string want = header_ + '\n';
    const std::string head = read_at(fd_, 0, std::min<std::uint64_t>(size, want.size()), path_);
    if (size > 0) resumed_ = true;
    if (size < want.size()) {
      // Empty, or a header cut short by a kill: only a prefix of ours may be replaced.
      if (want.compare(0, head.size(), head) != 0)
        throw CsvFormatError(path_.string() + ": first line '" + shorten(head) + "' is not this recorder's header '" + shorten(header_) +
                             "'; refusing to append another format (move the file away or use another --output-dir)");
      if (size > 0 && ::ftruncate(fd_, 0) != 0) throw std::runtime_error(sys_error("truncate", path_));
      dropped_bytes_ = size;
      if (!append(want)) throw std::runtime_error(error_);
      return;
    }
    if (head != want) {
      const std::string first = read_at(fd_, 0, std::min<std::uint64_t>(size, 4096), path_);
      throw CsvFormatError(path_.string() + ": header '" + shorten(first.substr(0, first.find('\n'))) + "' differs from this recorder's '" +
                           shorten(header_) + "'; refusing to append another format (move the file away or use another --output-dir)");
    }
    const std::uint64_t data0 = want.size();
    auto tail = [&] {
      const std::uint64_t n = std::min(size - data0, kTailChunk);
      return std::pair{size - n, read_at(fd_, size - n, n, path_)};
    };
    if (size > data0) {
      auto [off, chunk] = tail();
      if (chunk.back() != '\n') {
        const auto nl = chunk.rfind('\n');
        std::uint64_t keep = 0;
        if (nl != std::string::npos) keep = off + nl + 1;
        else if (off == data0) keep = data0;  // the only data line is partial
        else throw std::runtime_error(path_.string() + ": last line is longer than 64 KiB; not a recorder file?");
        if (::ftruncate(fd_, static_cast<off_t>(keep)) != 0) throw std::runtime_error(sys_error("truncate", path_));
        dropped_bytes_ = size - keep;
        size = keep;
      }
    }
    if (size > data0) {
      auto [off, chunk] = tail();
      chunk.pop_back();  // its '\n'
      const auto nl = chunk.rfind('\n');
      if (nl == std::string::npos && off != data0)
        throw std::runtime_error(path_.string() + ": last line is longer than 64 KiB; not a recorder file?");
      last_row_ = nl == std::string::npos ? chunk : chunk.substr(nl + 1);
    }
  } catch (...) {
    ::close(fd_);
    fd_ = -1;
    throw;
  }
}

CsvFile::~CsvFile() {
  if (fd_ >= 0) ::close(fd_);
}

bool CsvFile::append(std::string_view line) {
  const char* p = line.data();
  std::size_t n = line.size();
  while (n > 0) {
    const ssize_t w = ::write(fd_, p, n);
    if (w < 0 && errno == EINTR) continue;
    if (w <= 0) {
      error_ = sys_error("write", path_);
      return false;
    }
    p += w;
    n -= static_cast<std::size_t>(w);
  }
  return true;
}

std::optional<std::uint64_t> CsvFile::last_row_first_u64() const {
  if (!last_row_) return std::nullopt;
  return to_u64(std::string_view(*last_row_).substr(0, last_row_->find(',')));
}

std::optional<std::uint64_t> CsvFile::last_row_last_u64() const {
  if (!last_row_) return std::nullopt;
  const auto c = last_row_->rfind(',');
  return to_u64(c == std::string::npos ? std::string_view(*last_row_) : std::string_view(*last_row_).substr(c + 1));
}

void append_quoted(std::string& row, std::string_view field) {
  row += '"';
  for (char c : field) {
    if (c == '"') row += "\"\"";
    else if (c == '\n' || c == '\r') row += ' ';
    else row += c;
  }
  row += '"';
}

}  // namespace ecoflight::recorder
