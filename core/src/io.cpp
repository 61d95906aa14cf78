#include <mtk/error.hpp>
#include <mtk/io.hpp>

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <chrono>
#include <climits>
#include <csignal>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <fstream>
#include <memory>
#include <mutex>

namespace mtk {

namespace fs = std::filesystem;

struct InputSource::State {
  std::string name;
  std::optional<fs::path> path;
  std::string owned;  // memory sources and pipes
  // Small files, read whole: not zero-filled first (a std::string would be), which was a
  // tenth of converting a folder of BVH files.
  std::unique_ptr<char[]> file_bytes;
  const char* mapped = nullptr;
  std::size_t mapped_size = 0;
  int guard = -1;  // the mapping's slot among the guarded ones (see map_guarded)
  std::string_view view;

  ~State();
};

namespace {

[[noreturn]] void throw_io(const std::string& what, const std::string& file, int err) {
  throw Error(ErrorCode::io, what + ": " + std::strerror(err), SourceLocation{file, 0, 0});
}

std::size_t page_size() {
  static const std::size_t size = static_cast<std::size_t>(sysconf(_SC_PAGESIZE));
  return size;
}

// ---- a mapped file cut short while it is read ---------------------------------------------
//
// Reading a page of a mapping past the end of a file another program truncated raises
// SIGBUS, which would end mtk with no message. The handler maps a page of zeros over the
// lost page and marks the mapping; the parser reads zeros, and the registry turns the mark
// into an error naming the file. Slots are fixed, so the handler walks no pointer that
// could dangle.

struct GuardedMapping {
  std::atomic<std::uintptr_t> begin{0}, end{0};
  std::atomic<bool> lost{false};
};
constexpr int guarded_slots = 256;
GuardedMapping guarded_mappings[guarded_slots];
std::mutex guard_mutex;  // claims and frees slots; the handler only reads them
struct sigaction previous_bus_action;
std::uintptr_t guard_page_size = 4096;

void on_bus_error(int signal, siginfo_t* info, void* context) {
  const auto address = reinterpret_cast<std::uintptr_t>(info->si_addr);
  for (auto& m : guarded_mappings) {
    const std::uintptr_t begin = m.begin.load(std::memory_order_acquire);
    if (begin == 0 || address < begin || address >= m.end.load(std::memory_order_acquire)) continue;
    void* page = reinterpret_cast<void*>(address & ~(guard_page_size - 1));
    if (mmap(page, guard_page_size, PROT_READ, MAP_PRIVATE | MAP_ANONYMOUS | MAP_FIXED, -1, 0) != MAP_FAILED) {
      m.lost.store(true, std::memory_order_release);
      return;  // the read is retried, and sees zeros
    }
  }
  // Not a mapping of ours: what would have happened without this handler.
  if (previous_bus_action.sa_flags & SA_SIGINFO) {
    if (previous_bus_action.sa_sigaction) return previous_bus_action.sa_sigaction(signal, info, context);
  } else if (previous_bus_action.sa_handler != SIG_DFL && previous_bus_action.sa_handler != SIG_IGN) {
    return previous_bus_action.sa_handler(signal);
  }
  struct sigaction fallback {};
  fallback.sa_handler = SIG_DFL;
  sigemptyset(&fallback.sa_mask);
  sigaction(SIGBUS, &fallback, nullptr);  // the fault repeats and ends the process as before
}

// A slot for [begin, begin + size), or -1 when all are taken (then the file is read instead).
int guard_mapping(const char* begin, std::size_t size) {
  static std::once_flag installed;
  std::call_once(installed, [] {
    guard_page_size = static_cast<std::uintptr_t>(sysconf(_SC_PAGESIZE));
    struct sigaction action {};
    action.sa_sigaction = on_bus_error;
    action.sa_flags = SA_SIGINFO | SA_NODEFER;
    sigemptyset(&action.sa_mask);
    sigaction(SIGBUS, &action, &previous_bus_action);
  });
  std::lock_guard<std::mutex> lock(guard_mutex);
  for (int k = 0; k < guarded_slots; ++k) {
    GuardedMapping& m = guarded_mappings[k];
    if (m.begin.load() != 0) continue;
    m.lost.store(false);
    m.end.store(reinterpret_cast<std::uintptr_t>(begin) + size, std::memory_order_release);
    m.begin.store(reinterpret_cast<std::uintptr_t>(begin), std::memory_order_release);
    return k;
  }
  return -1;
}

void unguard_mapping(int slot) {
  std::lock_guard<std::mutex> lock(guard_mutex);
  guarded_mappings[slot].begin.store(0, std::memory_order_release);
  guarded_mappings[slot].end.store(0, std::memory_order_release);
}

}  // namespace

InputSource::State::~State() {
  if (guard >= 0) unguard_mapping(guard);
  if (mapped) munmap(const_cast<char*>(mapped), mapped_size);
}

bool InputSource::cut_short_while_read() const {
  return state_->guard >= 0 && guarded_mappings[state_->guard].lost.load(std::memory_order_acquire);
}

InputSource InputSource::from_file(const fs::path& path) {
  auto state = std::make_shared<State>();
  const bool standard_input = is_standard_stream(path);
  state->name = standard_input ? "<stdin>" : path.string();
  if (!standard_input) state->path = path;
  int fd = standard_input ? STDIN_FILENO : ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) throw_io("cannot open", state->name, errno);
  auto close_fd = [&] {
    if (!standard_input) ::close(fd);
  };
  struct stat st {};
  if (fstat(fd, &st) != 0) {
    int err = errno;
    close_fd();
    throw_io("cannot stat", state->name, err);
  }
  if (S_ISDIR(st.st_mode)) {
    close_fd();
    throw Error(ErrorCode::io, "is a directory, not a file", SourceLocation{state->name, 0, 0});
  }
  if (S_ISCHR(st.st_mode) || S_ISBLK(st.st_mode) || S_ISSOCK(st.st_mode)) {
    // /dev/zero or a terminal never ends: a device is no motion file.
    close_fd();
    throw Error(ErrorCode::io,
                std::string("is a ") + (S_ISSOCK(st.st_mode) ? "socket" : "device") + ", not a file (read standard input with '-')",
                SourceLocation{state->name, 0, 0});
  }
  // Small files are read, not mapped: unmapping costs a TLB flush on every core the
  // process ran on, a quarter of the time of importing a 100 KB BVH again and again (perf).
  // Larger ones are mapped: a fresh process faults in a read buffer page by page, and
  // converting a folder of 0.3-4 MB BVH files, a process each, took 5.5 s read, 4.7 mapped.
  constexpr off_t small_file_bytes = off_t{256} << 10;
  if (S_ISREG(st.st_mode) && st.st_size > 0 && st.st_size < small_file_bytes) {
    const auto size = static_cast<std::size_t>(st.st_size);
    state->file_bytes.reset(new char[size]);
    std::size_t got = 0;
    while (got < size) {
      const ssize_t n = ::read(fd, state->file_bytes.get() + got, size - got);
      if (n < 0 && errno == EINTR) continue;
      if (n < 0) {
        int err = errno;
        close_fd();
        throw_io("cannot read", state->name, err);
      }
      if (n == 0) break;  // the file shrank since fstat
      got += static_cast<std::size_t>(n);
    }
    // All of it, unless the file grew since fstat: then what was read goes first and the
    // loop below appends the rest.
    char probe;
    ssize_t more = 0;
    while ((more = ::read(fd, &probe, 1)) < 0 && errno == EINTR) {}
    if (more == 0) {
      close_fd();
      state->view = std::string_view(state->file_bytes.get(), got);
      InputSource source;
      source.state_ = std::move(state);
      return source;
    }
    state->owned.assign(state->file_bytes.get(), got);
    if (more > 0) state->owned.push_back(probe);
    state->file_bytes.reset();
  } else if (S_ISREG(st.st_mode) && st.st_size > 0) {
    // Populated at once: every file is read whole, and mapping its pages in one call instead
    // of a fault per few pages took `mtk info` of a 41 MB BVH from 96 to 67 ms in its read.
    void* p = mmap(nullptr, static_cast<std::size_t>(st.st_size), PROT_READ, MAP_PRIVATE | MAP_POPULATE, fd, 0);
    const int guard = p != MAP_FAILED ? guard_mapping(static_cast<const char*>(p), static_cast<std::size_t>(st.st_size)) : -1;
    if (p != MAP_FAILED && guard < 0) munmap(p, static_cast<std::size_t>(st.st_size));
    if (p != MAP_FAILED && guard >= 0) {
      madvise(p, static_cast<std::size_t>(st.st_size), MADV_SEQUENTIAL);
      state->guard = guard;
      state->mapped = static_cast<const char*>(p);
      state->mapped_size = static_cast<std::size_t>(st.st_size);
      state->view = std::string_view(state->mapped, state->mapped_size);
      close_fd();
      InputSource source;
      source.state_ = std::move(state);
      return source;
    }
  }
  // Pipes, empty files, and anything mmap refuses: read it, up to a bound.
  char buffer[1 << 16];
  // Room for all an unsized file may hold, taken once: doubling would touch twice the bound.
  if (S_ISREG(st.st_mode) && st.st_size == 0) state->owned.reserve(max_unsized_file_bytes + sizeof buffer);
  for (;;) {
    ssize_t n = ::read(fd, buffer, sizeof buffer);
    if (n < 0) {
      if (errno == EINTR) continue;
      int err = errno;
      close_fd();
      throw_io("cannot read", state->name, err);
    }
    if (n == 0) break;
    // A pipe may hold a large clip; a "regular" file that said it was empty (/proc,
    // /sys) and streams on is no motion file.
    const std::size_t bound = S_ISREG(st.st_mode) && st.st_size == 0 ? max_unsized_file_bytes : max_pipe_bytes;
    if (state->owned.size() + static_cast<std::size_t>(n) > bound && (!S_ISREG(st.st_mode) || st.st_size == 0)) {
      close_fd();
      throw Error(ErrorCode::bad_input,
                  "stopped reading after " + std::to_string(bound >> 20) + " MB from " +
                      (S_ISREG(st.st_mode) ? "a file whose size is stated as 0 (a /proc or /sys file?)" : "a stream that does not end"),
                  SourceLocation{state->name, 0, 0});
    }
    state->owned.append(buffer, static_cast<std::size_t>(n));
  }
  close_fd();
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

// ---- temporaries a signal must not leave behind -------------------------------------------

namespace {

// A lock-free list the signal handler can walk: nodes are never freed, only marked free
// and reused, so the handler never follows a dangling pointer.
struct TemporaryNode {
  enum : int { free_node, claimed, live };
  std::atomic<int> state{claimed};
  char* path = nullptr;  // never freed: the handler may be reading it
  std::size_t capacity = 0;
  TemporaryNode* next = nullptr;
};
std::atomic<TemporaryNode*> temporaries{nullptr};
// How many nodes are free: with none (a synth of 100,000 files waiting for one commit), a
// new temporary takes a new node at once instead of walking the whole list for one.
std::atomic<long> free_temporaries{0};

TemporaryNode* remember_temporary(const fs::path& path) {
  const std::size_t size = path.native().size() + 1;
  TemporaryNode* node = nullptr;
  if (free_temporaries.load() > 0)
    for (TemporaryNode* n = temporaries.load(); n && !node; n = n->next) {
      int expected = TemporaryNode::free_node;
      if (n->capacity >= size && n->state.compare_exchange_strong(expected, TemporaryNode::claimed)) {
        node = n;
        --free_temporaries;
      }
    }
  const bool fresh = !node;
  if (fresh) {
    node = new TemporaryNode;
    node->path = new char[size];
    node->capacity = size;
  }
  std::memcpy(node->path, path.c_str(), size);
  node->state.store(TemporaryNode::live);
  if (fresh) {
    node->next = temporaries.load();
    while (!temporaries.compare_exchange_weak(node->next, node)) {}
  }
  return node;
}

void forget_temporary(TemporaryNode* node) {
  if (!node) return;
  node->state.store(TemporaryNode::free_node);
  ++free_temporaries;
}

void remove_temporaries_and_reraise(int signal) {
  for (TemporaryNode* n = temporaries.load(); n; n = n->next)
    if (n->state.load() == TemporaryNode::live) ::unlink(n->path);
  struct sigaction action {};
  action.sa_handler = SIG_DFL;
  sigemptyset(&action.sa_mask);
  sigaction(signal, &action, nullptr);
  ::raise(signal);
}

// The process's file creation mask, read without changing it (umask() would, for every thread).
mode_t current_umask() {
  static const mode_t mask = [] {
    std::ifstream status("/proc/self/status");
    std::string line;
    while (std::getline(status, line))
      if (line.rfind("Umask:", 0) == 0) return static_cast<mode_t>(std::strtoul(line.c_str() + 6, nullptr, 8));
    return static_cast<mode_t>(022);
  }();
  return mask;
}

// Writes all of `bytes`, across short writes and signals; false with `error` set on failure.
bool write_whole(int fd, std::string_view bytes, int& error) {
  while (!bytes.empty()) {
    const ssize_t n = ::write(fd, bytes.data(), bytes.size());
    if (n < 0) {
      if (errno == EINTR) continue;
      error = errno;
      return false;
    }
    bytes.remove_prefix(static_cast<std::size_t>(n));
  }
  return true;
}

// A streambuf over a file descriptor that keeps the errno of a failed write, so the
// message says why ("No space left on device"), not just that it failed.
class DescriptorBuffer : public std::streambuf {
 public:
  void attach(int fd) {
    fd_ = fd;
    buffer_ = std::make_unique_for_overwrite<char[]>(buffer_size);
    setp(buffer_.get(), buffer_.get() + buffer_size);
  }
  // The buffer goes once the file is written: sinks waiting for their commit (a synth of
  // 100,000 clips) held 64 KB each.
  void release() {
    buffer_.reset();
    setp(nullptr, nullptr);
  }
  int error() const { return error_; }
  bool drain() {
    if (!buffer_) return true;
    if (!write_all(pbase(), static_cast<std::size_t>(pptr() - pbase()))) return false;
    setp(buffer_.get(), buffer_.get() + buffer_size);
    return true;
  }

 protected:
  int overflow(int c) override {
    if (!buffer_ || !drain()) return traits_type::eof();
    if (!traits_type::eq_int_type(c, traits_type::eof())) {
      *pptr() = traits_type::to_char_type(c);
      pbump(1);
    }
    return traits_type::not_eof(c);
  }
  int sync() override { return drain() ? 0 : -1; }
  std::streamsize xsputn(const char* s, std::streamsize n) override {
    const auto room = static_cast<std::streamsize>(epptr() - pptr());
    if (n <= room) {
      std::memcpy(pptr(), s, static_cast<std::size_t>(n));
      pbump(static_cast<int>(n));
      return n;
    }
    if (!drain() || !write_all(s, static_cast<std::size_t>(n))) return 0;
    return n;
  }

 private:
  bool write_all(const char* data, std::size_t size) { return !error_ && write_whole(fd_, std::string_view(data, size), error_); }
  static constexpr std::size_t buffer_size = std::size_t{1} << 16;
  int fd_ = -1;
  int error_ = 0;
  std::unique_ptr<char[]> buffer_;
};

// Follows a chain of symbolic links to the path they finally name (which may not exist).
fs::path follow_links(const fs::path& path) {
  fs::path current = path;
  for (int hops = 0; hops < 40; ++hops) {
    struct stat st {};
    if (::lstat(current.c_str(), &st) != 0 || !S_ISLNK(st.st_mode)) return current;
    std::error_code ec;
    fs::path link = fs::read_symlink(current, ec);
    if (ec) throw_io("cannot follow link", path.string(), ec.value());
    current = link.is_absolute() ? link : current.parent_path() / link;
  }
  throw_io("cannot follow link", path.string(), ELOOP);
}

// Paths that name a stream of this process (/dev/stdout, /dev/fd/N, /proc/self/fd/N):
// written straight through even when they lead to a regular file, which belongs to
// whoever opened the stream (a shell's "> out.bvh", perhaps with >>).
bool names_process_stream(const fs::path& path) {
  const std::string text = path.lexically_normal().string();
  if (text == "/dev/stdout" || text == "/dev/stderr" || text.rfind("/dev/fd/", 0) == 0) return true;
  return text.rfind("/proc/", 0) == 0 && text.find("/fd/") != std::string::npos;
}

// The descriptor a process-stream path stands for ("-" and /dev/stdout: 1), or -1.
int process_stream_descriptor(const fs::path& path) {
  if (is_standard_stream(path)) return STDOUT_FILENO;
  const std::string text = path.lexically_normal().string();
  if (text == "/dev/stdout") return STDOUT_FILENO;
  if (text == "/dev/stderr") return STDERR_FILENO;
  for (const char* prefix : {"/dev/fd/", "/proc/self/fd/"}) {
    if (text.rfind(prefix, 0) != 0) continue;
    int fd = -1;
    const char* digits = text.c_str() + std::strlen(prefix);
    auto [end, ec] = std::from_chars(digits, text.c_str() + text.size(), fd);
    if (ec == std::errc() && *end == '\0' && fcntl(fd, F_GETFD) >= 0) return fd;
  }
  return -1;
}

std::string random_suffix() {
  static std::atomic<unsigned long long> counter{0};
  static const char alphabet[] = "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789";
  unsigned long long x =
      (static_cast<unsigned long long>(::getpid()) << 32) ^ counter++ ^
      static_cast<unsigned long long>(std::chrono::steady_clock::now().time_since_epoch().count()) * 0x9E3779B97F4A7C15ull;
  std::string out;
  for (int i = 0; i < 8; ++i) {
    x ^= x >> 29;
    x *= 0xBF58476D1CE4E5B9ull;
    out += alphabet[x % 62];
  }
  return out;
}

// A name beside `target` for a temporary or a backup: short, so that targets near the
// 255-byte name limit still have room ("." + 16 bytes of the name + ".mtk-PID-XXXXXXXX"),
// and naming its process, so a later run can tell one that `kill -9` left behind.
fs::path sibling_name(const fs::path& target, const char* kind) {
  std::string stem = target.filename().string().substr(0, 16);
  return target.parent_path() / ("." + stem + "." + kind + "-" + std::to_string(::getpid()) + "-" + random_suffix());
}

// When this process started (near enough: when libmtk_core was loaded).
const std::time_t process_start = std::time(nullptr);

// Removes, once per folder per process, the temporaries and backups of this naming that a
// killed run left: files of this user, older than this run, whose process is gone (a name
// without a process, from mtk 0.1, only by age).
void remove_stale_temporaries(const fs::path& folder) {
  static std::mutex mutex;
  static std::vector<fs::path> done;
  std::lock_guard<std::mutex> lock(mutex);
  const fs::path key = folder.empty() ? fs::path(".") : folder;
  if (std::find(done.begin(), done.end(), key) != done.end()) return;
  done.push_back(key);
  std::error_code ec;
  for (const auto& item : fs::directory_iterator(key, ec)) {
    const std::string name = item.path().filename().string();
    if (name.size() < 2 || name[0] != '.') continue;
    std::size_t kind = name.rfind(".mtk-");
    if (kind == std::string::npos) kind = name.rfind(".old-");
    if (kind == std::string::npos || kind < 2 || kind > 17) continue;
    const std::string tail = name.substr(kind + 5);  // "PID-XXXXXXXX" or "XXXXXXXX"
    auto random_part = [](std::string_view s) {
      return s.size() == 8 && std::all_of(s.begin(), s.end(), [](char c) { return std::isalnum(static_cast<unsigned char>(c)); });
    };
    long pid = -1;
    if (const std::size_t dash = tail.find('-'); dash != std::string::npos) {
      const auto [end, err] = std::from_chars(tail.data(), tail.data() + dash, pid);
      if (err != std::errc() || end != tail.data() + dash || !random_part(std::string_view(tail).substr(dash + 1))) continue;
    } else if (!random_part(tail)) {
      continue;
    }
    struct stat st {};
    if (::lstat(item.path().c_str(), &st) != 0 || !S_ISREG(st.st_mode) || st.st_uid != ::geteuid() || st.st_mtime >= process_start)
      continue;
    if (pid > 0 && (pid == ::getpid() || ::kill(static_cast<pid_t>(pid), 0) == 0 || errno != ESRCH)) continue;
    ::unlink(item.path().c_str());
  }
}

// A link in a folder others can write to may be theirs: one that belongs to someone other
// than this user or root is not followed (as Linux's fs.protected_symlinks rules for
// sticky folders, here everywhere), so root writing to /tmp/out.bvh never replaces a file
// another user's link names.
void refuse_foreign_links(const fs::path& path) {
  fs::path current = path;
  for (int hops = 0; hops < 40; ++hops) {
    struct stat st {};
    if (::lstat(current.c_str(), &st) != 0 || !S_ISLNK(st.st_mode)) return;
    if (st.st_uid != ::geteuid() && st.st_uid != 0)
      throw Error(ErrorCode::io,
                  (current == path ? std::string("is a symbolic link") : "leads through the symbolic link " + current.string()) +
                      " of another user (uid " + std::to_string(st.st_uid) +
                      "); mtk follows links of its own user or root only, and writes nothing there",
                  SourceLocation{path.string()});
    std::error_code ec;
    fs::path link = fs::read_symlink(current, ec);
    if (ec) return;
    current = link.is_absolute() ? link : current.parent_path() / link;
  }
}

}  // namespace

void remove_temporaries_on_signals() {
  for (int signal : {SIGINT, SIGTERM, SIGHUP}) {
    struct sigaction old {};
    if (sigaction(signal, nullptr, &old) != 0 || old.sa_handler == SIG_IGN) continue;  // nohup stays nohup
    struct sigaction action {};
    action.sa_handler = remove_temporaries_and_reraise;
    sigemptyset(&action.sa_mask);
    sigaction(signal, &action, nullptr);
  }
}

bool is_standard_stream(const fs::path& path) { return path == "-"; }

// ---- FileOutputSink ----------------------------------------------------------------------

struct FileOutputSink::Pending {
  enum class Kind { replace, held };
  Kind kind = Kind::replace;
  fs::path target;     // as given, for messages and lookups
  fs::path resolved;   // where the bytes go (symlinks followed)
  fs::path temporary;  // replace: the exclusive temporary beside `resolved`
  TemporaryNode* remembered = nullptr;
  int fd = -1;
  DescriptorBuffer file_buffer;
  std::stringbuf held;  // held: bytes for a FIFO, device or standard output
  std::ostream stream{nullptr};

  ~Pending() {
    if (fd >= 0) ::close(fd);
  }
};

FileOutputSink::FileOutputSink(fs::path path) : path_(std::move(path)) {}

FileOutputSink::~FileOutputSink() {
  if (committed_) return;
  for (auto& p : pending_) {
    if (p->kind != Pending::Kind::replace) continue;
    ::unlink(p->temporary.c_str());  // ~Pending closes its descriptor
    forget_temporary(p->remembered);
  }
  // Innermost first; a folder something else has written into since stays.
  for (auto it = created_folders_.rbegin(); it != created_folders_.rend(); ++it) ::rmdir(it->c_str());
}

FileOutputSink::Pending& FileOutputSink::open(const fs::path& target) {
  auto pending = std::make_unique<Pending>();
  Pending& p = *pending;
  p.target = target;
  const std::string name = target.string();
  if (is_standard_stream(target)) {
    if (&target != &path_ && target != path_)
      throw Error(ErrorCode::usage, "standard output holds one file, and this export writes a second one", SourceLocation{name});
    p.kind = Pending::Kind::held;
  } else {
    if (!names_process_stream(target)) refuse_foreign_links(target);
    struct stat st {};
    const bool exists = ::stat(target.c_str(), &st) == 0;
    if (exists && S_ISDIR(st.st_mode)) throw Error(ErrorCode::usage, "output is a directory, not a file", SourceLocation{name});
    if ((exists && !S_ISREG(st.st_mode)) || names_process_stream(target)) {
      p.kind = Pending::Kind::held;  // a FIFO, device or socket cannot be replaced: write into it
    }
    if (p.kind == Pending::Kind::replace) {
      // Missing folders on the way are made, outermost first (as mkdir -p), and remembered.
      std::vector<fs::path> missing;
      for (fs::path folder = target.parent_path(); !folder.empty() && ::access(folder.c_str(), F_OK) != 0 && errno == ENOENT;
           folder = folder.parent_path()) {
        missing.push_back(folder);
        if (folder == folder.root_path()) break;
      }
      for (auto it = missing.rbegin(); it != missing.rend(); ++it) {
        if (::mkdir(it->c_str(), 0777) != 0 && errno != EEXIST) throw_io("cannot create the folder " + it->string(), name, errno);
        created_folders_.push_back(*it);
      }
      p.resolved = follow_links(target);
      remove_stale_temporaries(p.resolved.parent_path());
      mode_t mode = 0666 & ~current_umask();
      if (exists) mode = st.st_mode & 07777;
      for (int attempt = 0;; ++attempt) {
        p.temporary = sibling_name(p.resolved, "mtk");
        p.fd = ::open(p.temporary.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, 0600);
        if (p.fd >= 0) break;
        if (errno != EEXIST || attempt > 100) throw_io("cannot write", name, errno);
      }
      p.remembered = remember_temporary(p.temporary);
      // The replaced file's permissions (and owner, where we may set it), not the
      // creation mask's.
      if (::fchmod(p.fd, mode) != 0) {}
      if (exists && (st.st_uid != ::geteuid() || st.st_gid != ::getegid()))
        if (::fchown(p.fd, st.st_uid, st.st_gid) != 0) {}
      p.file_buffer.attach(p.fd);
    }
  }
  p.stream.rdbuf(p.kind == Pending::Kind::replace ? static_cast<std::streambuf*>(&p.file_buffer) : &p.held);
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
  if (is_standard_stream(path_))
    throw Error(ErrorCode::usage,
                "this export writes a second file (" + path.filename().string() + ") beside its output; standard output holds only one",
                SourceLocation{"-"});
  return open(path).stream;
}

void FileOutputSink::finish() {
  for (auto& p : pending_) {
    if (p->kind != Pending::Kind::replace || p->fd < 0) continue;
    p->stream.flush();
    if (!p->file_buffer.drain() || !p->stream)
      throw_io("cannot write", p->target.string(), p->file_buffer.error() ? p->file_buffer.error() : EIO);
    const int fd = p->fd;
    p->fd = -1;
    p->file_buffer.release();
    if (::close(fd) != 0 && errno != EINTR) throw_io("cannot write", p->target.string(), errno);
  }
}

void FileOutputSink::commit() {
  if (committed_) return;
  finish();
  // Every target is checked, and every device opened, before the first rename.
  std::vector<int> held_fds(pending_.size(), -1);
  std::vector<bool> opened(pending_.size(), false);
  auto close_held = [&] {
    for (std::size_t i = 0; i < held_fds.size(); ++i)
      if (opened[i] && held_fds[i] >= 0) ::close(held_fds[i]), held_fds[i] = -1;
  };
  for (std::size_t i = 0; i < pending_.size(); ++i) {
    Pending& p = *pending_[i];
    if (p.kind == Pending::Kind::replace) {
      struct stat st {};
      if (::lstat(p.resolved.c_str(), &st) == 0 && S_ISDIR(st.st_mode)) {
        close_held();
        throw Error(ErrorCode::usage, "output is a directory, not a file", SourceLocation{p.target.string()});
      }
    } else if (const int fd = process_stream_descriptor(p.target); fd >= 0) {
      held_fds[i] = fd;  // the stream as the caller opened it (a shell's >> appends)
    } else {
      held_fds[i] = ::open(p.target.c_str(), O_WRONLY | O_CLOEXEC | O_NOCTTY);
      opened[i] = held_fds[i] >= 0;
      if (held_fds[i] < 0) {
        const int err = errno;
        close_held();
        throw_io("cannot write", p.target.string(), err);
      }
    }
  }
  // Renames, keeping a hard link to each replaced file while there is more than one, so a
  // failure half way puts every replaced file back.
  const bool several =
      std::count_if(pending_.begin(), pending_.end(), [](const auto& p) { return p->kind == Pending::Kind::replace; }) > 1 ||
      std::any_of(pending_.begin(), pending_.end(), [](const auto& p) { return p->kind == Pending::Kind::held; });
  struct Done {
    Pending* pending;
    fs::path backup;  // empty: there was no file before
  };
  std::vector<Done> done;
  auto undo = [&] {
    for (auto it = done.rbegin(); it != done.rend(); ++it) {
      if (it->backup.empty())
        ::unlink(it->pending->resolved.c_str());
      else
        ::rename(it->backup.c_str(), it->pending->resolved.c_str());
    }
    close_held();
  };
  for (auto& owned : pending_) {
    Pending& p = *owned;
    if (p.kind != Pending::Kind::replace) continue;
    fs::path backup;
    if (several && ::access(p.resolved.c_str(), F_OK) == 0) {
      for (int attempt = 0; backup.empty() && attempt < 100; ++attempt) {
        fs::path candidate = sibling_name(p.resolved, "old");
        if (::link(p.resolved.c_str(), candidate.c_str()) == 0)
          backup = candidate;
        else if (errno != EEXIST)
          break;  // no hard links here: go on without a way back
      }
    }
    if (::rename(p.temporary.c_str(), p.resolved.c_str()) != 0) {
      const int err = errno;
      if (!backup.empty()) ::unlink(backup.c_str());
      undo();
      throw_io("cannot write", p.target.string(), err);
    }
    forget_temporary(p.remembered);
    p.remembered = nullptr;
    done.push_back({&p, backup});
  }
  for (std::size_t i = 0; i < pending_.size(); ++i) {
    Pending& p = *pending_[i];
    if (p.kind != Pending::Kind::held) continue;
    int err = 0;
    const std::string bytes = p.held.str();
    if (!write_whole(held_fds[i], bytes, err)) {
      undo();
      throw_io("cannot write", p.target.string(), err);
    }
  }
  close_held();
  for (const Done& d : done)
    if (!d.backup.empty()) ::unlink(d.backup.c_str());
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
