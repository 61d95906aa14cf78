// Reading, filtering and writing, shared by `mtk convert` and `mtk filter`: one file, or a
// whole folder tree in parallel.
#include "conversion.hpp"

#include <mtk/threads.hpp>

#include <fcntl.h>
#include <poll.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstring>
#include <functional>
#include <map>
#include <thread>

namespace mtk::cli {

namespace fs = std::filesystem;

namespace {

void convert_one(Context& context, const ConvertSettings& s, const fs::path& in, const fs::path& out, Diagnostics& diagnostics) {
  std::error_code ec;
  if (fs::is_directory(out, ec))
    throw Error(ErrorCode::usage, "output is a directory, not a file (a folder converts only a folder)", SourceLocation{out.string()});
  Timings& timings = context.timings;
  const Exporter& exporter = context.registry.exporter_for(out, s.to);
  const OpenedInput input = open_input(context.registry, s.input, in, &exporter);
  const std::uintmax_t input_bytes = input.source.bytes().size();
  timings.input_bytes += input_bytes;
  timings.lap("open");
  Clip clip = context.registry.read(*input.importer, input.source, input.importer_options, diagnostics);
  timings.lap("read (" + input.importer->info().name + ")", Timings::amount(input_bytes, timings.since_lap(), clip.motion.frame_count()));
  for (const auto& [name, options] : s.filters) {
    clip = context.registry.apply(context.registry.filter(name), std::move(clip), options, diagnostics);
    timings.lap("filter " + name);
  }
  FileOutputSink sink(out);
  context.registry.write(exporter, clip, sink, input.exporter_options, diagnostics);
  const double write_seconds = timings.since_lap();
  timings.lap("write (" + exporter.info().name + ")");
  const std::size_t write_phase = timings.phase_count() - 1;
  sink.commit();
  timings.lap("commit");
  ec.clear();
  const std::uintmax_t written = fs::is_regular_file(out, ec) ? fs::file_size(out, ec) : 0;
  if (written > 0 && !ec) timings.set_detail(write_phase, Timings::amount(written, write_seconds));
}

// Collects warnings of one file so parallel workers do not interleave them.
class BufferedDiagnostics : public Diagnostics {
 public:
  void warning(const std::string& message) override { lines.push_back(message); }
  std::vector<std::string> lines;
};

class ProgressBar {
 public:
  ProgressBar(std::size_t total, bool enabled) : total_(total), enabled_(enabled && isatty(STDERR_FILENO)) {}
  void update(std::size_t done, std::size_t failed) {
    if (!enabled_) return;
    constexpr int width = 30;
    int filled = total_ ? static_cast<int>(width * done / total_) : width;
    std::string bar(static_cast<std::size_t>(filled), '=');
    bar.resize(width, ' ');
    std::cerr << "\r[" << bar << "] " << done << "/" << total_ << (failed ? " (" + std::to_string(failed) + " failed)" : "") << std::flush;
  }
  void finish() {
    if (enabled_) std::cerr << "\n";
  }

 private:
  std::size_t total_;
  bool enabled_;
};

// What one conversion of a batch reports to the parent process.
struct JobResult {
  std::string failure;  // empty: converted
  std::vector<std::string> warnings;
};

// The files of a batch are converted in worker processes, so that nothing a file does (a
// stack overflow in a third-party parser, an abort) can take the batch down: the parent
// hands each worker one file at a time over a socket and reads back its report. A worker
// that dies fails the file it held (named, with the signal) and is replaced, as is one
// whose file failed. A worker converts file after file: a process forked per file faulted
// in every buffer afresh (1,250 page faults a file, each dear on this virtual machine),
// which was two thirds of a batch's time.
class WorkerPool {
 public:
  using Job = std::function<JobResult(std::size_t index)>;
  explicit WorkerPool(Job job) : job_(std::move(job)) {}
  WorkerPool(const WorkerPool&) = delete;
  WorkerPool& operator=(const WorkerPool&) = delete;
  // Idle workers read the end of their socket and exit.
  ~WorkerPool() {
    for (Worker& w : pool_) ::close(w.socket);
    for (Worker& w : pool_)
      while (::waitpid(w.pid, nullptr, 0) < 0 && errno == EINTR) {}
  }

  // Hands file `index` to an idle worker, or to a new one if none is idle: the caller keeps
  // running() below the count of workers it wants.
  void start(std::size_t index, std::string name) {
    auto idle = std::find_if(pool_.begin(), pool_.end(), [](const Worker& w) { return !w.busy; });
    if (idle == pool_.end()) idle = pool_.insert(pool_.end(), spawn());
    idle->busy = true, idle->index = index, idle->name = std::move(name), idle->report.clear();
    const auto order = static_cast<std::uint64_t>(index);
    // A worker that died since its last report shows as the end of its socket at wait().
    (void)send_all(idle->socket, &order, sizeof order);
  }

  // Files handed out and not yet reported.
  std::size_t running() const {
    return static_cast<std::size_t>(std::count_if(pool_.begin(), pool_.end(), [](const Worker& w) { return w.busy; }));
  }

  // Waits for a worker to report, or to die; returns the file's index and its report.
  std::pair<std::size_t, JobResult> wait() {
    for (;;) {
      std::vector<pollfd> polls;
      std::vector<std::size_t> of;
      for (std::size_t i = 0; i < pool_.size(); ++i)
        if (pool_[i].busy) polls.push_back({pool_[i].socket, POLLIN, 0}), of.push_back(i);
      if (polls.empty()) throw Error(ErrorCode::internal, "waiting for a conversion while none runs");
      if (::poll(polls.data(), polls.size(), -1) < 0 && errno != EINTR)
        throw Error(ErrorCode::io, std::string("poll: ") + std::strerror(errno));
      for (std::size_t p = 0; p < polls.size(); ++p) {
        if (!(polls[p].revents & (POLLIN | POLLHUP | POLLERR))) continue;
        Worker& w = pool_[of[p]];
        char buffer[4096];
        const ssize_t n = ::recv(w.socket, buffer, sizeof buffer, 0);
        if (n < 0 && errno == EINTR) continue;
        if (n > 0) {
          w.report.append(buffer, static_cast<std::size_t>(n));
          std::uint64_t length = 0;
          if (w.report.size() < sizeof length) continue;
          std::memcpy(&length, w.report.data(), sizeof length);
          if (w.report.size() < sizeof length + length) continue;
          JobResult result = parse(w.report.substr(sizeof length, length));
          const std::size_t index = w.index;
          w.busy = false;
          if (!result.failure.empty()) retire(of[p]);
          return {index, std::move(result)};
        }
        // The end of the socket before a whole report: the worker died on this file.
        const std::size_t index = w.index;
        const std::string name = w.name;
        const int status = retire(of[p]);
        JobResult result;
        if (WIFSIGNALED(status)) {
          const int sig = WTERMSIG(status);
          result.failure =
              name + ": crashed (signal " + std::to_string(sig) + ", " + strsignal(sig) + ") while converting; nothing was written";
        } else {
          result.failure = name + ": the conversion ended without a report (exit status " + std::to_string(WEXITSTATUS(status)) + ")";
        }
        return {index, std::move(result)};
      }
    }
  }

 private:
  struct Worker {
    pid_t pid = -1;
    int socket = -1;  // the parent's end
    bool busy = false;
    std::size_t index = 0;
    std::string name;
    std::string report;  // received so far: its length (8 bytes), then the report
  };

  // Closes worker i's socket, waits for it to end and drops it; returns its wait status.
  // Used for a worker that died, and for one whose file failed (it exits after its report:
  // the parser that refused the file may have been left in a state no later file should meet).
  int retire(std::size_t i) {
    ::close(pool_[i].socket);
    int status = 0;
    while (::waitpid(pool_[i].pid, &status, 0) < 0 && errno == EINTR) {}
    pool_.erase(pool_.begin() + static_cast<std::ptrdiff_t>(i));
    return status;
  }

  static bool send_all(int socket, const void* data, std::size_t size) {
    const char* at = static_cast<const char*>(data);
    while (size > 0) {
      const ssize_t n = ::send(socket, at, size, MSG_NOSIGNAL);  // a dead peer is an error, not SIGPIPE
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) return false;
      at += n, size -= static_cast<std::size_t>(n);
    }
    return true;
  }
  static bool receive_all(int socket, void* data, std::size_t size) {
    char* at = static_cast<char*>(data);
    while (size > 0) {
      const ssize_t n = ::recv(socket, at, size, 0);
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) return false;
      at += n, size -= static_cast<std::size_t>(n);
    }
    return true;
  }

  Worker spawn() {
    int sockets[2];
    if (::socketpair(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0, sockets) != 0)
      throw Error(ErrorCode::io, std::string("cannot start a worker: ") + std::strerror(errno));
    std::cout.flush();
    const pid_t pid = ::fork();
    if (pid < 0) {
      ::close(sockets[0]), ::close(sockets[1]);
      throw Error(ErrorCode::io, std::string("cannot start a worker: ") + std::strerror(errno));
    }
    if (pid == 0) {
      // Only its own end: a copy of another worker's would keep that socket open after the
      // worker died (no end seen) or after the parent closed it (the worker never exits).
      for (const Worker& other : pool_) ::close(other.socket);
      ::close(sockets[0]);
      serve(sockets[1]);
    }
    ::close(sockets[1]);
    Worker w;
    w.pid = pid, w.socket = sockets[0];
    return w;
  }

  // The worker: file after file until the parent closes its end.
  [[noreturn]] void serve(int socket) {
    for (;;) {
      std::uint64_t index = 0;
      if (!receive_all(socket, &index, sizeof index)) ::_exit(0);
      const JobResult result = job_(static_cast<std::size_t>(index));
      std::string report = (result.failure.empty() ? "O" : "F" + result.failure) + '\0';
      for (const auto& w : result.warnings) report += w + '\0';
      const auto length = static_cast<std::uint64_t>(report.size());
      if (!send_all(socket, &length, sizeof length) || !send_all(socket, report.data(), report.size()) || !result.failure.empty())
        ::_exit(0);
    }
  }

  static JobResult parse(const std::string& report) {
    JobResult result;
    std::size_t start = 0;
    bool first = true;
    while (start < report.size()) {
      std::size_t end = report.find('\0', start);
      if (end == std::string::npos) end = report.size();
      std::string item = report.substr(start, end - start);
      if (first) {
        if (!item.empty() && item[0] == 'F') result.failure = item.substr(1);
        first = false;
      } else {
        result.warnings.push_back(std::move(item));
      }
      start = end + 1;
    }
    return result;
  }

  Job job_;
  std::vector<Worker> pool_;
};

// Folders a batch creates, so that those left empty by failed conversions go again.
class CreatedFolders {
 public:
  void make(const fs::path& dir) {
    std::vector<fs::path> missing;
    std::error_code ec;
    for (fs::path d = dir; !d.empty() && !fs::exists(d, ec); d = d.parent_path()) {
      missing.push_back(d);
      if (d == d.parent_path()) break;
    }
    fs::create_directories(dir, ec);
    if (ec) throw Error(ErrorCode::io, "cannot create folder: " + ec.message(), SourceLocation{dir.string(), 0, 0});
    created_.insert(created_.end(), missing.begin(), missing.end());  // deepest first
  }
  void remove_empty() {
    std::sort(created_.begin(), created_.end(), [](const fs::path& a, const fs::path& b) { return a.native().size() > b.native().size(); });
    for (const fs::path& d : created_) ::rmdir(d.c_str());  // fails, as it should, on a folder that holds anything
  }

 private:
  std::vector<fs::path> created_;
};

// Many inputs into the folder s.output, each at its place below what named it.
int convert_tree(Context& context, const ConvertSettings& s) {
  if (s.to.empty())
    throw Error(ErrorCode::usage, "converting a folder or several files needs --to FORMAT (exporters decide the extension)");
  if (is_standard_stream(s.output)) throw Error(ErrorCode::usage, "a folder or several files convert into a folder, not standard output");
  const Exporter& exporter = context.registry.exporter_for(fs::path(), s.to);
  if (exporter.info().extensions.empty()) throw Error(ErrorCode::usage, "exporter " + s.to + " declares no file extension");
  const std::string extension = "." + exporter.info().extensions.front();
  const fs::path out_root(s.output);
  std::error_code ec;
  if (fs::exists(out_root, ec) && !fs::is_directory(out_root, ec))
    throw Error(ErrorCode::usage, "output must be a folder for a folder or several inputs", SourceLocation{s.output});
  const std::vector<InputFile> inputs = input_files(context, s.input);
  std::vector<fs::path> files;
  for (const InputFile& f : inputs) files.push_back(f.path);

  // Outputs, and inputs that would write the same output (07_01.amc and 07_01.bvh): those
  // are reported, not silently overwritten.
  std::vector<fs::path> outputs;
  std::map<fs::path, std::size_t> first_with_output;
  std::vector<std::string> failures;
  std::vector<bool> runs(files.size(), true);
  for (std::size_t i = 0; i < files.size(); ++i) {
    fs::path out = out_root / inputs[i].relative;
    out.replace_extension(extension);
    auto [it, fresh] = first_with_output.emplace(out, i);
    if (!fresh) {
      for (std::size_t k : {it->second, i}) {
        if (!runs[k]) continue;
        runs[k] = false;
        failures.push_back(files[k].string() + ": would write " + out.string() + ", as " +
                           files[k == i ? it->second : i].filename().string() + " would; not converted (convert them one by one)");
      }
    }
    outputs.push_back(out);
  }

  const unsigned budget = thread_budget();
  // -j N: N conversions at once on at most N cores, as `make -j N` means (so `-j 1` is one
  // core, for a machine shared with other work); by default all cores.
  const unsigned cores = s.jobs ? std::min(s.jobs, budget) : budget;
  // More workers than cores only compete for them (-j 100 started 101 processes on 2
  // cores): capped at the cores mtk may use, which MTK_THREADS raises for a user who means it.
  unsigned jobs = s.jobs ? std::min(s.jobs, budget) : budget;
  if (s.jobs > budget && !context.quiet)
    std::cerr << "mtk: note: -j " << s.jobs << ": " << budget << " worker" << (budget == 1 ? "" : "s")
              << ", one per core mtk may use (MTK_THREADS=" << s.jobs << " allows more)\n";
  jobs = std::min<unsigned>(jobs, static_cast<unsigned>(files.size()));
  ProgressBar bar(files.size(), !context.quiet);
  CreatedFolders folders;
  WorkerPool pool([&context, &s, &files, &outputs, cores, jobs](std::size_t index) {
    // The cores shared among the workers: each parses and formats on its part of them.
    set_thread_budget(std::max(1u, cores / jobs));
    const fs::path& in = files[index];
    JobResult result;
    BufferedDiagnostics diagnostics;
    try {
      convert_one(context, s, in, outputs[index], diagnostics);
    } catch (const Error& e) {
      result.failure = e.what();
      if (e.where().file.empty()) result.failure = in.string() + ": " + result.failure;
    } catch (const std::exception& e) {
      result.failure = in.string() + ": internal error: " + e.what();
    }
    result.warnings = std::move(diagnostics.lines);
    return result;
  });
  std::size_t next = 0, done = failures.size();
  std::uintmax_t converted_bytes = 0;  // for --timings
  auto collect = [&] {
    auto [index, result] = pool.wait();
    if (!result.failure.empty()) failures.push_back(result.failure);
    if (context.timings.enabled && result.failure.empty()) {  // a stat per file only when asked for
      std::error_code size_error;
      const std::uintmax_t size = fs::file_size(files[index], size_error);
      if (!size_error) converted_bytes += size;
    }
    for (const auto& w : result.warnings) context.diagnostics.warning(w);
    bar.update(++done, failures.size());
  };
  for (; next < files.size(); ++next) {
    if (!runs[next]) continue;
    while (pool.running() >= jobs) collect();
    try {
      folders.make(outputs[next].parent_path());
    } catch (const Error& e) {
      failures.push_back(files[next].string() + ": " + e.what());
      bar.update(++done, failures.size());
      continue;
    }
    pool.start(next, files[next].string());
  }
  while (pool.running() > 0) collect();
  bar.finish();
  folders.remove_empty();
  {
    // The batch as a whole: its files run in worker processes, whose phases are their own.
    const double seconds = context.timings.since_lap();
    const std::size_t converted = files.size() - failures.size();
    char rate[96];
    std::snprintf(rate, sizeof rate, ", %.1f files/s, %u jobs", seconds > 0 ? static_cast<double>(converted) / seconds : 0.0, jobs);
    context.timings.lap("convert " + std::to_string(converted) + " files", Timings::amount(converted_bytes, seconds) + rate);
  }
  std::sort(failures.begin(), failures.end());
  std::cerr << "converted " << (files.size() - failures.size()) << " of " << files.size() << " files into " << s.output << "\n";
  if (!failures.empty()) {
    std::cerr << failures.size() << " failed:\n";
    for (const auto& f : failures) std::cerr << "  " << printable(f) << "\n";
    return 2;
  }
  return 0;
}

}  // namespace

void add_conversion_options(CLI::App& app, ConvertSettings& settings) {
  // One positional list, split at run time: CLI11 gives a list before a required single
  // positional nothing (the output would be missing).
  app.add_option("paths", settings.input.paths,
                 "INPUT... OUTPUT: input files, folders (converted recursively) or quoted patterns ('mocap/**/*.amc'), then the output "
                 "file, or the output folder for a folder or several inputs")
      ->required()
      ->expected(2, -1)
      ->type_name("INPUT... OUTPUT");
  add_input_options(app, settings.input, "plugin option KEY=VALUE (in.KEY / out.KEY to pick a side); repeatable");
  app.add_option("--to", settings.to, "output format (exporter name), instead of the extension")->type_name("FMT");
  app.add_option("--filter", settings.filter_specs, "filter NAME[:KEY=VALUE[,KEY=VALUE...]], applied in order; repeatable")
      ->type_name("FILTER");
  app.add_option("-j,--jobs", settings.jobs, "convert many inputs N at a time, on at most N cores (default: all cores)")->type_name("N");
}

int run_conversion(Context& context, ConvertSettings& settings) {
  settings.output = settings.input.paths.back();
  settings.input.paths.pop_back();
  settings.filters = resolve_filter_specs(context.registry, settings.filter_specs);
  if (names_many(settings.input)) return convert_tree(context, settings);
  convert_one(context, settings, settings.input.paths[0], settings.output, context.diagnostics);
  return 0;
}

Command add_convert(CLI::App& parent, Context& context) {
  auto settings = std::make_shared<ConvertSettings>();
  CLI::App* app = parent.add_subcommand("convert", "convert a motion file (or a folder of them) to another format, optionally filtered");
  add_conversion_options(*app, *settings);
  return {app, [&context, settings] { return run_conversion(context, *settings); }};
}

}  // namespace mtk::cli
