#include <mtk/error.hpp>
#include <mtk/io.hpp>

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <fstream>

namespace mtk {

namespace fs = std::filesystem;

struct InputSource::State {
  std::string name;
  std::optional<fs::path> path;
  std::string owned;  // memory sources and pipes
  const char* mapped = nullptr;
  std::size_t mapped_size = 0;
  std::string_view view;

  ~State() {
    if (mapped) munmap(const_cast<char*>(mapped), mapped_size);
  }
};

namespace {

[[noreturn]] void throw_io(const std::string& what, const std::string& file, int err) {
  throw Error(ErrorCode::io, what + ": " + std::strerror(err), SourceLocation{file, 0, 0});
}

std::size_t page_size() {
  static const std::size_t size = static_cast<std::size_t>(sysconf(_SC_PAGESIZE));
  return size;
}

}  // namespace

InputSource InputSource::from_file(const fs::path& path) {
  auto state = std::make_shared<State>();
  state->name = path.string();
  state->path = path;
  int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) throw_io("cannot open", state->name, errno);
  struct stat st {};
  if (fstat(fd, &st) != 0) {
    int err = errno;
    ::close(fd);
    throw_io("cannot stat", state->name, err);
  }
  if (S_ISDIR(st.st_mode)) {
    ::close(fd);
    throw Error(ErrorCode::io, "is a directory, not a file", SourceLocation{state->name, 0, 0});
  }
  if (S_ISREG(st.st_mode) && st.st_size > 0) {
    void* p = mmap(nullptr, static_cast<std::size_t>(st.st_size), PROT_READ, MAP_PRIVATE, fd, 0);
    if (p != MAP_FAILED) {
      madvise(p, static_cast<std::size_t>(st.st_size), MADV_SEQUENTIAL);
      state->mapped = static_cast<const char*>(p);
      state->mapped_size = static_cast<std::size_t>(st.st_size);
      state->view = std::string_view(state->mapped, state->mapped_size);
      ::close(fd);
      InputSource source;
      source.state_ = std::move(state);
      return source;
    }
  }
  // Pipes, empty files, and anything mmap refuses: read it.
  char buffer[1 << 16];
  for (;;) {
    ssize_t n = ::read(fd, buffer, sizeof buffer);
    if (n < 0) {
      if (errno == EINTR) continue;
      int err = errno;
      ::close(fd);
      throw_io("cannot read", state->name, err);
    }
    if (n == 0) break;
    state->owned.append(buffer, static_cast<std::size_t>(n));
  }
  ::close(fd);
  state->view = state->owned;
  InputSource source;
  source.state_ = std::move(state);
  return source;
}

InputSource InputSource::from_memory(std::string_view data, std::string name) {
  auto state = std::make_shared<State>();
  state->name = std::move(name);
  state->owned.assign(data);
  state->view = state->owned;
  InputSource source;
  source.state_ = std::move(state);
  return source;
}

std::string_view InputSource::bytes() const { return state_->view; }

std::string_view InputSource::head(std::size_t max_bytes) const { return state_->view.substr(0, max_bytes); }

const std::string& InputSource::name() const { return state_->name; }

const std::optional<fs::path>& InputSource::path() const { return state_->path; }

std::string lower_extension(const fs::path& path) {
  std::string ext = path.extension().string();
  if (!ext.empty() && ext[0] == '.') ext.erase(0, 1);
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return ext;
}

std::string InputSource::extension() const { return lower_extension(state_->path ? *state_->path : fs::path(state_->name)); }

void InputSource::release(std::size_t begin, std::size_t end) const {
  if (!state_->mapped) return;
  // Whole pages inside the range only: a page shared with bytes still to be read stays.
  const std::size_t page = page_size();
  std::size_t first = (begin + page - 1) / page * page;
  std::size_t last = std::min(end, state_->mapped_size) / page * page;
  if (last > first) madvise(const_cast<char*>(state_->mapped) + first, last - first, MADV_DONTNEED);
}

struct FileOutputSink::Pending {
  fs::path target;
  fs::path temporary;
  std::ofstream stream;
};

FileOutputSink::FileOutputSink(fs::path path) : path_(std::move(path)) {}

FileOutputSink::~FileOutputSink() {
  if (committed_) return;
  for (auto& p : pending_) {
    p->stream.close();
    std::error_code ignored;
    fs::remove(p->temporary, ignored);
  }
}

FileOutputSink::Pending& FileOutputSink::open(const fs::path& target) {
  static std::atomic<unsigned> counter{0};
  auto pending = std::make_unique<Pending>();
  pending->target = target;
  fs::path dir = target.parent_path();
  pending->temporary = dir / ("." + target.filename().string() + ".mtk-" + std::to_string(::getpid()) + "-" +
                              std::to_string(counter++) + ".tmp");
  pending->stream.open(pending->temporary, std::ios::binary | std::ios::trunc);
  if (!pending->stream) throw_io("cannot write", target.string(), errno);
  pending_.push_back(std::move(pending));
  return *pending_.back();
}

std::ostream& FileOutputSink::stream() {
  for (auto& p : pending_)
    if (p->target == path_) return p->stream;
  return open(path_).stream;
}

std::ostream& FileOutputSink::sibling(const fs::path& path) {
  for (auto& p : pending_)
    if (p->target == path) return p->stream;
  return open(path).stream;
}

void FileOutputSink::commit() {
  for (auto& p : pending_) {
    p->stream.flush();
    if (!p->stream) throw_io("cannot write", p->target.string(), errno ? errno : EIO);
    p->stream.close();
    if (p->stream.fail()) throw_io("cannot write", p->target.string(), errno ? errno : EIO);
  }
  for (auto& p : pending_) {
    std::error_code ec;
    fs::rename(p->temporary, p->target, ec);
    if (ec) throw Error(ErrorCode::io, "cannot write: " + ec.message(), SourceLocation{p->target.string(), 0, 0});
  }
  committed_ = true;
}

std::string MemoryOutputSink::sibling_text(const fs::path& path) const {
  auto it = siblings_.find(path.string());
  return it == siblings_.end() ? std::string() : it->second.str();
}

std::string read_text_file(const fs::path& path) {
  InputSource source = InputSource::from_file(path);
  return std::string(source.bytes());
}

}  // namespace mtk
