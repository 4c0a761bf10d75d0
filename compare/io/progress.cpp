#include "compare/io/progress.hpp"

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <iomanip>
#include <ostream>
#include <sstream>

namespace silo {

std::string format_duration(double seconds) {
  if (!std::isfinite(seconds) || seconds < 0) return "--";
  const auto s = static_cast<long>(std::lround(seconds));
  std::ostringstream o;
  if (s >= 3600) o << s / 3600 << "h" << std::setw(2) << std::setfill('0') << (s % 3600) / 60 << "m";
  else if (s >= 60) o << s / 60 << "m" << std::setw(2) << std::setfill('0') << s % 60 << "s";
  else o << s << "s";
  return o.str();
}

Progress::Progress(std::ostream& out, double plain_interval)
    : Progress(out, ::isatty(STDERR_FILENO) != 0, plain_interval) {}

Progress::Progress(std::ostream& out, bool live, double plain_interval)
    : out_(out), live_(live), plain_interval_(plain_interval) {}

void Progress::update(const std::string& task, const std::string& phase, double done, double total,
                      double rate, const std::string& rate_unit) {
  std::lock_guard lock(mutex_);
  const auto now = Clock::now();
  auto [it, fresh] = tasks_.try_emplace(task);
  TaskState& st = it->second;
  if (fresh || st.phase != phase) {
    st.started = now;
    st.phase = phase;
    st.last_print = now - std::chrono::hours(1);
  }
  const double since_print = std::chrono::duration<double>(now - st.last_print).count();
  if (since_print < (live_ ? 0.25 : plain_interval_)) return;
  st.last_print = now;
  const double elapsed = std::chrono::duration<double>(now - st.started).count();
  const double fraction = total > 0 ? std::min(1.0, done / total) : 0.0;
  const double eta = fraction > 0 ? elapsed * (1 - fraction) / fraction : -1;
  std::ostringstream line;
  line << task << "  " << phase << "  t = " << std::fixed << std::setprecision(1) << done << " / "
       << total << "  " << std::scientific << std::setprecision(2) << rate << " " << rate_unit
       << "  ETA " << format_duration(eta);
  if (live_) {
    constexpr int kBar = 24;
    const int filled = static_cast<int>(fraction * kBar);
    out_ << "\r\033[K[" << std::string(static_cast<std::size_t>(filled), '#')
         << std::string(static_cast<std::size_t>(kBar - filled), '.') << "] " << line.str()
         << std::flush;
    line_open_ = true;
  } else {
    out_ << line.str() << '\n' << std::flush;
  }
}

void Progress::message(const std::string& text) {
  std::lock_guard lock(mutex_);
  if (line_open_) out_ << "\r\033[K";
  line_open_ = false;
  out_ << text << '\n' << std::flush;
}

void Progress::finish(const std::string& task) {
  std::lock_guard lock(mutex_);
  tasks_.erase(task);
  if (line_open_) out_ << "\r\033[K" << std::flush;
  line_open_ = false;
}

}  // namespace silo
