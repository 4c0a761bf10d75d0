// Progress of long work on stderr: phase, simulated time, throughput, ETA. A live bar redrawn in
// place on a terminal; plain lines at most every `plain_interval` seconds otherwise (logs, CI).
// Thread-safe, so ensemble runs on several threads can report through one instance.
#pragma once

#include <chrono>
#include <iosfwd>
#include <map>
#include <mutex>
#include <string>

namespace silo {

class Progress {
 public:
  explicit Progress(std::ostream& out, double plain_interval = 10.0);
  Progress(std::ostream& out, bool live, double plain_interval);

  // `task` identifies a line (e.g. "run 3/10"); done/total in simulated time units.
  void update(const std::string& task, const std::string& phase, double done, double total,
              double rate, const std::string& rate_unit);
  void message(const std::string& text);  // a whole line, e.g. a warning
  void finish(const std::string& task);

 private:
  using Clock = std::chrono::steady_clock;
  struct TaskState {
    Clock::time_point started, last_print;
    std::string phase;
  };
  std::ostream& out_;
  bool live_;
  double plain_interval_;
  std::mutex mutex_;
  std::map<std::string, TaskState> tasks_;
  bool line_open_ = false;
};

std::string format_duration(double seconds);

}  // namespace silo
