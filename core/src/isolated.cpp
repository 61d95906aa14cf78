#include <mtk/detail/isolated.hpp>
#include <mtk/error.hpp>

#include <fcntl.h>
#include <malloc.h>
#include <poll.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <csignal>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <new>

#if defined(__has_feature)
#if __has_feature(address_sanitizer)
#define MTK_ISOLATED_UNDER_ASAN 1
#endif
#endif
#if defined(__SANITIZE_ADDRESS__)
#define MTK_ISOLATED_UNDER_ASAN 1
#endif

namespace mtk {

namespace {

// What the child says before it ends: a tag and the bytes of a result or an error.
constexpr char result_tag = 'R', error_tag = 'E';
constexpr int out_of_memory_status = 86;

void append_u32(std::string& out, std::uint32_t v) { out.append(reinterpret_cast<const char*>(&v), 4); }
void append_text(std::string& out, const std::string& s) {
  append_u32(out, static_cast<std::uint32_t>(s.size()));
  out += s;
}

std::string encode_error(const Error& e) {
  std::string out(1, static_cast<char>(e.code()));
  append_text(out, e.message());
  append_text(out, e.where().file);
  append_u32(out, static_cast<std::uint32_t>(e.where().line));
  append_u32(out, static_cast<std::uint32_t>(e.where().column));
  append_text(out, e.plugin());
  return out;
}

// The child's error, or nullopt-like failure when the bytes are not one.
bool decode_error(std::string_view bytes, Error& out) {
  std::size_t at = 0;
  auto u32 = [&](std::uint32_t& v) {
    if (bytes.size() - at < 4) return false;
    std::memcpy(&v, bytes.data() + at, 4);
    at += 4;
    return true;
  };
  auto text = [&](std::string& s) {
    std::uint32_t n = 0;
    if (!u32(n) || n > bytes.size() - at) return false;
    s.assign(bytes.substr(at, n));
    at += n;
    return true;
  };
  if (bytes.empty() || static_cast<unsigned char>(bytes[0]) > static_cast<unsigned>(ErrorCode::internal)) return false;
  const auto code = static_cast<ErrorCode>(bytes[0]);
  at = 1;
  std::string message, file, plugin;
  std::uint32_t line = 0, column = 0;
  if (!text(message) || !text(file) || !u32(line) || !u32(column) || !text(plugin) || at != bytes.size()) return false;
  out = Error(code, message, SourceLocation{file, static_cast<int>(line), static_cast<int>(column)}, plugin);
  return true;
}

bool write_all(int fd, const char* data, std::size_t size) {
  while (size > 0) {
    const ssize_t n = ::write(fd, data, size);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return false;
    data += n;
    size -= static_cast<std::size_t>(n);
  }
  return true;
}

// The address space the process has mapped, in bytes (0 if unknown).
std::size_t mapped_bytes() {
  std::FILE* f = std::fopen("/proc/self/statm", "r");
  if (!f) return 0;
  unsigned long pages = 0;
  const int got = std::fscanf(f, "%lu", &pages);
  std::fclose(f);
  return got == 1 ? pages * static_cast<std::size_t>(sysconf(_SC_PAGESIZE)) : 0;
}

[[noreturn]] void run_child(int out_fd, int err_fd, const std::function<std::string()>& work, const IsolationLimits& limits) {
  // What the library prints (an assertion's text) goes to the parent, which quotes it.
  ::dup2(err_fd, STDERR_FILENO);
  // The parent's handlers remove the parent's temporaries; a signal meant for this child
  // must not.
  for (int s : {SIGINT, SIGTERM, SIGHUP}) std::signal(s, SIG_DFL);
  std::set_new_handler([] { _exit(out_of_memory_status); });
  // One heap: a thread's arena would reserve 64 MB of address space against the limit.
  mallopt(M_ARENA_MAX, 1);
#ifndef MTK_ISOLATED_UNDER_ASAN
  if (limits.memory_bytes > 0) {
    if (const std::size_t base = mapped_bytes(); base > 0) {
      rlimit as{};
      as.rlim_cur = as.rlim_max = base + limits.memory_bytes;
      setrlimit(RLIMIT_AS, &as);
    }
  }
#endif
  if (limits.cpu_seconds > 0) {
    rlimit cpu{};
    cpu.rlim_cur = static_cast<rlim_t>(std::ceil(limits.cpu_seconds));
    cpu.rlim_max = cpu.rlim_cur + 1;
    setrlimit(RLIMIT_CPU, &cpu);
  }
  std::string message;
  try {
    message = result_tag + work();
  } catch (const Error& e) {
    message = error_tag + encode_error(e);
  } catch (const std::bad_alloc&) {
    _exit(out_of_memory_status);
  } catch (const std::exception& e) {
    message = error_tag + encode_error(Error(ErrorCode::bad_input, e.what()));
  } catch (...) {
    message = error_tag + encode_error(Error(ErrorCode::bad_input, "unknown exception"));
  }
  // _exit: the parent's atexit handlers and static destructors are the parent's.
  _exit(write_all(out_fd, message.data(), message.size()) ? 0 : 1);
}

}  // namespace

std::string run_isolated(const std::function<std::string()>& work, const IsolationLimits& limits, const std::string& file,
                         const std::string& who) {
  if (const char* in_process = std::getenv("MTK_IN_PROCESS"); in_process && std::string(in_process) == "1") return work();
  int fds[2], err[2];
  if (::pipe2(fds, O_CLOEXEC) != 0) throw Error(ErrorCode::io, std::string("cannot make a pipe: ") + std::strerror(errno), {file});
  if (::pipe2(err, O_CLOEXEC) != 0) {
    const int e = errno;
    ::close(fds[0]);
    ::close(fds[1]);
    throw Error(ErrorCode::io, std::string("cannot make a pipe: ") + std::strerror(e), {file});
  }
  const pid_t pid = ::fork();
  if (pid < 0) {
    const int e = errno;
    for (int fd : {fds[0], fds[1], err[0], err[1]}) ::close(fd);
    throw Error(ErrorCode::io, std::string("cannot start a process to read it: ") + std::strerror(e), {file});
  }
  if (pid == 0) {
    ::close(fds[0]);
    ::close(err[0]);
    run_child(fds[1], err[1], work, limits);
  }
  ::close(fds[1]);
  ::close(err[1]);
  // Both pipes at once: a child that prints much must not stall on a full pipe.
  std::string received, printed;
  char buffer[1 << 16];
  pollfd watch[2] = {{fds[0], POLLIN, 0}, {err[0], POLLIN, 0}};
  int open = 2;
  while (open > 0) {
    if (::poll(watch, 2, -1) < 0) {
      if (errno == EINTR) continue;
      break;
    }
    for (int k = 0; k < 2; ++k) {
      if (watch[k].fd < 0 || !(watch[k].revents & (POLLIN | POLLHUP | POLLERR))) continue;
      const ssize_t n = ::read(watch[k].fd, buffer, sizeof buffer);
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) {
        ::close(watch[k].fd);
        watch[k].fd = -1;
        --open;
        continue;
      }
      if (k == 0) {
        received.append(buffer, static_cast<std::size_t>(n));
      } else {
        printed.append(buffer, static_cast<std::size_t>(n));
        if (printed.size() > 8192) printed.erase(0, printed.size() - 4096);  // the last lines tell
      }
    }
  }
  int status = 0;
  pid_t waited = 0;
  while ((waited = ::waitpid(pid, &status, 0)) < 0 && errno == EINTR) {}
  // ECHILD: the embedding program reaps children itself (SIGCHLD ignored); what was
  // received then tells.
  const bool exited_cleanly = waited < 0 ? true : WIFEXITED(status) && WEXITSTATUS(status) == 0;
  if (exited_cleanly && !received.empty() && received[0] == result_tag) return received.substr(1);
  if (exited_cleanly && !received.empty() && received[0] == error_tag) {
    Error e(ErrorCode::internal, "");
    if (decode_error(std::string_view(received).substr(1), e)) throw e;
  }
  const double megabytes = static_cast<double>(limits.memory_bytes) / (1 << 20);
  std::string why;
  if (waited > 0 && WIFEXITED(status) && WEXITSTATUS(status) == out_of_memory_status) {
    char mb[32];
    std::snprintf(mb, sizeof mb, "%.0f", megabytes);
    why = who + " needs more memory than the budget of " + mb + " MB to read this file" +
          (limits.memory_hint.empty() ? std::string() : "; raise it with " + limits.memory_hint);
  } else if (waited > 0 && WIFSIGNALED(status) && WTERMSIG(status) == SIGXCPU) {
    why = who + " did not finish reading this file within " + std::to_string(static_cast<long>(limits.cpu_seconds)) + " s of CPU time";
  } else if (waited > 0 && WIFSIGNALED(status)) {
    const int signal = WTERMSIG(status);
    const char* name = strsignal(signal);
    why = who + " crashed reading this file (signal " + std::to_string(signal) + ", " + (name ? name : "unknown") + ")";
    // The library's last words (an assertion names its check), escaped.
    while (!printed.empty() && (printed.back() == '\n' || printed.back() == '\r')) printed.pop_back();
    if (const std::size_t line = printed.find_last_of('\n'); line != std::string::npos) printed.erase(0, line + 1);
    if (!printed.empty()) why += ": " + printable(printed.substr(0, 300));
  } else {
    why = who + " ended without an answer reading this file (exit status " +
          std::to_string(waited > 0 && WIFEXITED(status) ? WEXITSTATUS(status) : -1) + ")";
  }
  throw Error(ErrorCode::bad_input, why, SourceLocation{file});
}

}  // namespace mtk
