// A progress line for long commands: "<label> done/total  rate/s  ETA" rewritten in place on a
// terminal (stderr is a TTY), silent otherwise (scripts read the --report JSON instead).
#pragma once

#include <chrono>
#include <string>

namespace dexpbd::app {

class Progress {
 public:
  /// `unit` names what is counted (e.g. "demos", "sessions").
  Progress(std::string label, long total, std::string unit);
  ~Progress();  ///< ends the line (finish())
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;

  /// Sets the number of finished items and redraws (at most every 100 ms, always at the end).
  void update(long done, const std::string& detail = {});
  /// Draws the final state and ends the line; idempotent.
  void finish();
  bool enabled() const { return enabled_; }

 private:
  void draw(const std::string& detail);
  std::string label_, unit_;
  long total_ = 0, done_ = 0;
  bool enabled_ = false, finished_ = false;
  std::chrono::steady_clock::time_point start_, last_draw_;
};

}  // namespace dexpbd::app
