#pragma once
// mtk --timings: the wall-clock time of each phase of a command (loading the plugins,
// opening, reading, each filter, writing, committing the output), printed to standard
// error when the command ends, with the CPU time and peak memory of the process, so a user
// sees where the time of a run goes.

#include <chrono>
#include <cstdint>
#include <ostream>
#include <string>
#include <vector>

namespace mtk::cli {

class Timings {
 public:
  using Clock = std::chrono::steady_clock;

  bool enabled = false;
  std::uintmax_t input_bytes = 0;  // what the command read, set by it: peak memory is put against it

  // Ends the phase running since the last lap (or since the object was made) as `phase`;
  // `detail` says what it handled ("41.3 MB, 55,020 frames"). A phase named again (mtk info
  // over many files) adds its time to the first and counts the times instead.
  void lap(std::string phase, std::string detail = "");
  // The bytes and frames behind a phase, as the detail text lap() takes.
  static std::string amount(std::uintmax_t bytes, double seconds, long long frames = -1);
  // Seconds since the last lap, for details that quote a rate.
  double since_lap() const;
  std::size_t phase_count() const { return phases_.size(); }
  // For what is known only later (the bytes of an output once it is committed).
  void set_detail(std::size_t phase, std::string detail) { phases_.at(phase).detail = std::move(detail); }

  void print(std::ostream& out) const;

 private:
  struct Phase {
    std::string name, detail;
    double seconds;
    int times = 1;
  };
  Clock::time_point start_ = Clock::now(), last_ = start_;
  double resident_at_start_ = resident_bytes();  // the program and its libraries, before any work
  static double resident_bytes();
  std::vector<Phase> phases_;
};

}  // namespace mtk::cli
