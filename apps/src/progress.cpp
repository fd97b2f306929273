#include "dexpbd/app/progress.hpp"

#include <unistd.h>

#include <cstdio>
#include <utility>

namespace dexpbd::app {

namespace {
std::string format_seconds(double s) {
  char buf[32];
  if (s < 60.0) {
    std::snprintf(buf, sizeof buf, "%.0fs", s);
  } else if (s < 3600.0) {
    std::snprintf(buf, sizeof buf, "%dm%02ds", static_cast<int>(s) / 60, static_cast<int>(s) % 60);
  } else {
    std::snprintf(buf, sizeof buf, "%dh%02dm", static_cast<int>(s) / 3600,
                  (static_cast<int>(s) / 60) % 60);
  }
  return buf;
}
}  // namespace

Progress::Progress(std::string label, long total, std::string unit)
    : label_(std::move(label)),
      unit_(std::move(unit)),
      total_(total),
      enabled_(::isatty(STDERR_FILENO) == 1),
      start_(std::chrono::steady_clock::now()),
      last_draw_(start_) {}

Progress::~Progress() { finish(); }

void Progress::update(long done, const std::string& detail) {
  done_ = done;
  if (!enabled_ || finished_) return;
  const auto now = std::chrono::steady_clock::now();
  if (done_ < total_ && now - last_draw_ < std::chrono::milliseconds(100)) return;
  last_draw_ = now;
  draw(detail);
}

void Progress::draw(const std::string& detail) {
  const double elapsed =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  const double rate = elapsed > 0.0 ? static_cast<double>(done_) / elapsed : 0.0;
  std::string eta = "?";
  if (done_ >= total_) {
    eta = "done in " + format_seconds(elapsed);
  } else if (rate > 0.0) {
    eta = "ETA " + format_seconds(static_cast<double>(total_ - done_) / rate);
  }
  std::fprintf(stderr, "\r\033[K%s %ld/%ld %s  %.2f %s/s  %s%s%s", label_.c_str(), done_, total_,
               unit_.c_str(), rate, unit_.c_str(), eta.c_str(), detail.empty() ? "" : "  ",
               detail.c_str());
  std::fflush(stderr);
}

void Progress::finish() {
  if (finished_) return;
  finished_ = true;
  if (!enabled_) return;
  draw({});
  std::fputc('\n', stderr);
}

}  // namespace dexpbd::app
